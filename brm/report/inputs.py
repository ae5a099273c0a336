"""The one input object of the report: everything the main job computed, as it computed it.

A report section (``brm.report.report.SECTIONS``) reads only this object and the thesis's own
numbers (``brm_kernel.thesis``), so every number in its prose comes from the data it describes.
A new section that needs a new result adds one field here (with a default, so the other
callers are unchanged).
"""

from dataclasses import dataclass, field

import pandas as pd


@dataclass(frozen=True)
class ReportInputs:
    """The main job's results. Keys ``(body, model)``; frequencies in Hz, SI units.

    cfg : brm.report.config.RunConfig of the run.
    sets : {(body, model): ModalSet}, the FE cantilever sets as written (unscaled by S).
    convergence : tables.convergence (empty at ``--mesh coarse``).
    attachment : the attachment fit (brm.studies.attachment_fit.fit), or None when the solid is not
        among the run's models.
    freefree : {model: brm_dyn FreeFreeResult} over the run's α grid, ω scaled by S.
    fig17 : {"with", "without"}: the thesis case at α = 0 with and without coupling.
    sensitivity : brm_dyn.freefree.thesis_case.ThesisSensitivity.
    coupling : {model: brm_dyn.freefree.coupling.CouplingComparison}.
    calculix : the CalculiX cross-check table, or None when it did not run.
    checks : tables.checks, every self-check with its status.
    times : {stage: wall time (s)}.
    layout : the brm_dyn Layout of the free-free sweep.
    control : brm.studies.thesis_control.ControlStudy, or None (no control section).
    truth : {model: brm.studies.truth.ModelTruth}, the free-free convergence study (empty: not run).
    skipped : the studies left out of this run (``--skip``/``--only``; brm.pipeline.STUDIES).
    cache_notes : {study: what the study cache did with it} (brm.cache.StudyCache.notes).
    uq : brm.uq.stage.UQResult of the config's [uq] table, or None (no uq section).
    figures : {PNG file name: bytes} of figures drawn ahead (brm.report.report.draw_ahead); a
        figure not in it is drawn when its section is written.
    """

    cfg: object
    sets: dict
    convergence: pd.DataFrame
    attachment: dict | None
    freefree: dict
    fig17: dict
    sensitivity: object
    coupling: dict
    calculix: pd.DataFrame | None
    checks: pd.DataFrame
    times: dict
    layout: object
    control: object = None
    truth: dict = field(default_factory=dict)
    skipped: tuple = ()
    cache_notes: dict = field(default_factory=dict)
    uq: object = None
    figures: dict = field(default_factory=dict)

    def skipped_note(self, stage: str) -> str | None:
        """The report's line for a study this run left out, or None when it was not left out."""
        if stage not in self.skipped:
            return None
        return (f"Skipped in this run (`--skip {stage}`, or an `--only` that does not name it): run without "
                f"`--skip {stage}`, or name it in `--only`, to compute it.\n")

    @property
    def models(self) -> list:
        """The run's element families in order (beam, shell, solid)."""
        return list(self.cfg.models)
