"""The main job's configuration, comparison tables, plots and report (used by pipeline.py).

The application layer: it may use every package (the tables and report read modal sets and
dynamics results; ``attachment_fit`` runs FE solves). The report is ``brm_report.report.write(dir,
ReportInputs(...))``, one section function per entry of ``brm_report.report.SECTIONS``.
"""

from brm_report.config import ConfigError, RunConfig, load_config
from brm_report.inputs import ReportInputs

__all__ = ["ConfigError", "ReportInputs", "RunConfig", "load_config"]
