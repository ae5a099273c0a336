"""The test run's shared fixtures, built once per run (session scope where they are read-only):
modal sets without fem (``tests.fixtures.modal_sets``) and FE-like truss sets
(``tests.fixtures.trusses``) and the thesis control study (``tests.fixtures.studies``), available to
every test directory."""

import os
from pathlib import Path

# Under -n (one worker per core), each worker's BLAS and OpenMP pools get one thread: with a
# thread per core in each worker's pools, the workers' threads contend for the cores (OpenBLAS's
# waiting threads spin; tests/fem/test_solver.py took twice the CPU). Set before numpy loads in
# the worker; inherited by the processes the tests start.
if "PYTEST_XDIST_WORKER" in os.environ:
    from brm_kernel.process import WORKER_THREADS  # imports no numpy

    for _name, _count in WORKER_THREADS.items():
        os.environ.setdefault(_name, _count)

import pytest

from tests.fixtures.modal_sets import fe_set, make_fe_set, thesis_sets, written_fe_set  # noqa: F401
from tests.fixtures.trusses import truss_layout, truss_sets, trusses  # noqa: F401
from tests.fixtures.studies import thesis_control_study  # noqa: F401



@pytest.hookimpl(trylast=True)
def pytest_configure(config):
    """Under ``-n`` without ``--dist``, each file on one worker (xdist's ``loadfile``); set here,
    not in addopts, so that pytest without xdist (or ``-p no:xdist``) still parses its options."""
    if getattr(config.option, "dist", "no") == "load" and "--dist" not in " ".join(config.invocation_params.args):
        config.option.dist = "loadfile"


# The longest files run first: with the README's `-n 2` (loadfile) each goes to one worker
# at the start and the rest fill in around them, instead of both landing last with one worker idle.
LONGEST_FIRST = tuple(Path(__file__).parent / name for name in ("test_pipeline.py", "test_pipeline_faults.py"))


def pytest_collection_modifyitems(config, items):
    items.sort(key=lambda item: item.path not in LONGEST_FIRST)  # stable: the order within each part is kept
