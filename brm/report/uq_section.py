"""The report's uncertainty section: the main job's uq stage (brm.uq.stage, when the run's
config has a ``[uq]`` table) — its files written into ``report/uq/`` (brm.uq.output: the same
files as ``python -m brm uq``) and its ``uq.md`` as the section's text, headings one level
down. Without a ``[uq]`` table the report has no such section."""

from pathlib import Path

from brm.report.inputs import ReportInputs
from brm.uq.output import write_outputs

TITLE = "## Uncertainty and sensitivity (the [uq] table)\n"
SUBDIR = "uq"


def uq_section(inp: ReportInputs, d: Path) -> str:
    cfg = inp.cfg.uq
    if cfg is None:
        return ""
    if inp.skipped_note("uq"):
        return "\n".join([TITLE, inp.skipped_note("uq")])
    res = inp.uq
    (d / SUBDIR).mkdir()
    paths = write_outputs(d / SUBDIR, cfg, res.table, res.summary, res.convergence, res.sobol, res.skipped)
    lines = paths[-1].read_text().split("\n")[1:]  # uq.md without its title
    body = "\n".join("#" + line if line.startswith("## ") else line for line in lines)
    return "\n".join([TITLE, f"The study of the config's `[uq]` table (brm/uq/config.py; the same study as "
                             f"`python -m brm uq` on that table), run as the stage `uq` (`--skip uq` leaves it out). "
                             f"Its files are in `{SUBDIR}/`.", body])
