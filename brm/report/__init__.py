"""The main job's configuration, comparison tables, plots and report (used by brm.pipeline).

The application layer: it may use every package (the tables and report read modal sets and
dynamics results; ``attachment_fit`` runs FE solves). The report is ``brm.report.report.write(dir,
ReportInputs(...))``, one section function per entry of ``brm.report.report.SECTIONS``.
The names below are loaded on first use (PEP 562 ``__getattr__``), so a command that needs one
writer (``brm.report.freefree_output``) does not import the configuration (fem) and pandas.
"""

from brm_kernel.lazy import lazy_exports

# public name -> the module that defines it
_HOMES = {"ConfigError": "brm.report.config", "RunConfig": "brm.report.config", "load_config": "brm.report.config",
          "ReportInputs": "brm.report.inputs"}
__all__ = ["ConfigError", "ReportInputs", "RunConfig", "load_config"]

__getattr__, __dir__ = lazy_exports(__name__, globals(), _HOMES)
