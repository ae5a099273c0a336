"""The main job's configuration, comparison tables, plots and report (used by brm.pipeline).

The application layer: it may use every package (the tables and report read modal sets and
dynamics results; ``attachment_fit`` runs FE solves). The report is ``brm.report.report.write(dir,
ReportInputs(...))``, one section function per entry of ``brm.report.report.SECTIONS``.
"""

from brm.report.config import ConfigError, RunConfig, load_config
from brm.report.inputs import ReportInputs

__all__ = ["ConfigError", "ReportInputs", "RunConfig", "load_config"]
