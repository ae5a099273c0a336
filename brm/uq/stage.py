"""The main job's uq stage (brm.pipeline, when its config has a ``[uq]`` table): the study of
``RunConfig.uq`` (brm.uq.config.main_job_uq_config) run whole in the stage's background worker
— its samples one after another there (``SERIAL``: the main job's other stages and background
studies already hold the cores) — and its statistics, as one cacheable :class:`UQResult`;
the report section (brm.report.uq_section) writes its files and its Markdown from it."""

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import pandas as pd

from brm.uq.model import run_study
from brm.uq.output import study_statistics

SERIAL = 1  # worker threads of the stage's executor: one, the samples in turn


@dataclass(frozen=True)
class UQResult:
    """A study's sample table (uq_samples.csv), summary, convergence, Sobol table (None for
    Monte Carlo) and {output: why it has no Sobol indices} (brm.uq.output.study_statistics)."""

    table: pd.DataFrame
    summary: pd.DataFrame
    convergence: pd.DataFrame
    sobol: pd.DataFrame | None
    skipped: dict


def main_job_study(r: dict) -> UQResult:
    """The stage's run: ``r["cfg"].uq`` (a brm.uq.config.UQConfig) sampled and summarized."""
    cfg = r["cfg"].uq
    with ThreadPoolExecutor(SERIAL) as executor:
        table = run_study(cfg, executor, progress=False)
    return UQResult(table, *study_statistics(cfg, table))
