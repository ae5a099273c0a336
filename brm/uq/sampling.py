"""The sample design of a study: points of the unit hypercube mapped through each input's
inverse CDF (brm.uq.distributions), one row per model evaluation.

- ``montecarlo``: N independent draws, ``numpy.random.default_rng(seed).random((N, D))``;
- ``sobol``: Saltelli's design for first-order and total indices (SALib.sample.sobol with
  ``calc_second_order=False``, scrambled Sobol sequence seeded with ``seed``): N (D + 2) rows in
  SALib's block order (A, AB_1 … AB_D, B), which brm.uq.statistics.sobol_indices expects.

The same seed gives the same table on every machine (numpy's PCG64 and SALib's scipy Sobol
engine are platform independent).
"""

import numpy as np
import pandas as pd


def salib(part: str):
    """SALib's ``sample`` or ``analyze`` Sobol module (the optional extra ``uq``, imported only
    for method = "sobol")."""
    import importlib

    try:
        return importlib.import_module(f"SALib.{part}.sobol")
    except ImportError:
        raise ModuleNotFoundError("method = 'sobol' needs the optional extra 'uq' (pip install -e \".[uq]\"): "
                                  "the package SALib is not installed") from None


def salib_problem(names) -> dict:
    """SALib's problem dict on the unit hypercube (the inverse CDFs do the rest)."""
    return {"num_vars": len(names), "names": list(names), "bounds": [[0.0, 1.0]] * len(names)}


def unit_design(n_inputs: int, samples: int, method: str, seed: int) -> np.ndarray:
    """(n_evaluations, n_inputs) points in [0, 1] (module docstring)."""
    if method == "sobol":
        sobol = salib("sample")
        return sobol.sample(salib_problem([f"x{i}" for i in range(n_inputs)]), samples, calc_second_order=False,
                            scramble=True, seed=seed)
    return np.random.default_rng(seed).random((samples, n_inputs))


def design(distributions: dict, samples: int, method: str, seed: int) -> pd.DataFrame:
    """One row per evaluation: ``sample`` (0-based) and one column per input (its name, SI),
    ``distributions`` {name: Distribution} in column order."""
    u = unit_design(len(distributions), samples, method, seed)
    table = pd.DataFrame({name: d.ppf(u[:, j]) for j, (name, d) in enumerate(distributions.items())})
    table.insert(0, "sample", np.arange(len(table)))
    return table
