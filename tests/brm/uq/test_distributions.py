"""brm.uq.distributions against scipy.stats' own distributions, and the refused tables."""

import math

import numpy as np
import pytest
from scipy import stats

from brm.uq.distributions import U_MARGIN, DistributionError, distribution_from_table

U = np.linspace(0.001, 0.999, 999)


@pytest.mark.parametrize("table, reference", [
    ({"distribution": "normal", "mean": 3.0, "std": 0.5}, stats.norm(3.0, 0.5)),
    ({"distribution": "normal", "mean": 3.0, "std": 0.5, "low": 2.9, "high": 4.0},
     stats.truncnorm((2.9 - 3.0) / 0.5, (4.0 - 3.0) / 0.5, loc=3.0, scale=0.5)),
    ({"distribution": "lognormal", "median": 1e8, "sigma_ln": 0.1}, stats.lognorm(0.1, scale=1e8)),
    ({"distribution": "uniform", "low": -1.0, "high": 2.0}, stats.uniform(-1.0, 3.0)),
])
def test_inverse_cdf_matches_scipy(table, reference):
    d = distribution_from_table(table, "inputs.x")
    np.testing.assert_allclose(d.ppf(U), reference.ppf(U), rtol=1e-9)


def test_truncated_lognormal_and_support():
    d = distribution_from_table({"distribution": "lognormal", "median": 2.0, "sigma_ln": 0.3, "low": 1.5, "high": 3.0},
                                "inputs.x")
    ref = stats.truncnorm((math.log(1.5) - math.log(2.0)) / 0.3, (math.log(3.0) - math.log(2.0)) / 0.3,
                          loc=math.log(2.0), scale=0.3)
    np.testing.assert_allclose(d.ppf(U), np.exp(ref.ppf(U)), rtol=1e-9)
    lo, hi = distribution_from_table({"distribution": "normal", "mean": 0.0, "std": 1.0}, "x").support
    assert lo == pytest.approx(stats.norm.ppf(U_MARGIN)) and hi == pytest.approx(-lo, rel=1e-4)  # 1 − 1e-15 rounds


@pytest.mark.parametrize("table, fragment", [
    ({"distribution": "gamma"}, "inputs.x.distribution = 'gamma'"),
    ({"distribution": "normal", "mean": 1.0, "std": 0.0}, "inputs.x.std = 0.0"),
    ({"distribution": "normal", "mean": 1.0, "std": 1.0, "sigma": 2.0}, "inputs.x.sigma = 2.0"),
    ({"distribution": "uniform", "low": 1.0, "high": 1.0}, "inputs.x.high = 1.0"),
    ({"distribution": "uniform", "low": 0.0, "high": 1.0, "mean": 0.5}, "inputs.x.mean"),
    ({"distribution": "lognormal", "median": -1.0, "sigma_ln": 0.1}, "inputs.x.median = -1.0"),
    ({"distribution": "normal", "mean": 0.0, "std": 1.0, "low": 40.0, "high": 41.0}, "inputs.x.low = 40.0"),
])
def test_bad_tables_name_the_key_and_value(table, fragment):
    with pytest.raises(DistributionError, match="allowed") as e:
        distribution_from_table(table, "inputs.x")
    assert fragment in str(e.value)
