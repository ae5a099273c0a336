"""Uncertainty and sensitivity studies of the free-free roots and the stability margins
(``python -m brm uq``): configuration and distributions (``config``, ``distributions``), the
sample design (``sampling``), the model evaluation on any executor (``model``), statistics and
Sobol indices (``statistics``), the files (``output``), the main job's stage ``uq`` for a
``[uq]`` table (``stage``)."""

from brm.uq.config import INPUTS, UQConfig, load_uq_config
from brm.uq.model import run_study
from brm.uq.output import write_outputs
from brm.uq.statistics import convergence, sobol_indices, summary

__all__ = ["INPUTS", "UQConfig", "load_uq_config", "run_study", "write_outputs", "summary", "convergence",
           "sobol_indices"]
