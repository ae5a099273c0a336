"""Distributions of the uncertain inputs (SI units), each an inverse CDF on the unit interval,
so that Monte Carlo draws and Saltelli's quasi-random design go through one map.

Config table ``[inputs.NAME]`` (brm.uq.config): ``distribution`` and its parameters —

- ``normal``: ``mean``, ``std`` (> 0);
- ``lognormal``: ``median`` (> 0), ``sigma_ln`` (> 0, the standard deviation of ln x);
- ``uniform``: ``low`` < ``high`` (its bounds; no truncation keys);

and for normal and lognormal optional ``low`` / ``high``: the distribution truncated to
[low, high] (conditioned on it, not clipped: x = F⁻¹(F(low) + u (F(high) − F(low)))). The
support (:attr:`Distribution.support`) is what brm.uq.config checks against each input's
physical range, before any work: u is kept in [U_MARGIN, 1 − U_MARGIN] (the probability outside
is 2e-15), so even an untruncated normal has a finite support.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr, ndtri

from brm_kernel.errors import InputError

PARAMETERS = {"normal": ("mean", "std"), "lognormal": ("median", "sigma_ln"), "uniform": ("low", "high")}
TRUNCATION = ("low", "high")
# u is kept inside [U_MARGIN, 1 − U_MARGIN]: a point of exactly 0 or 1 would map an untruncated
# normal to ±inf; this bounds every sample (Distribution.support), checked against physical ranges
U_MARGIN = 1e-15


class DistributionError(InputError):
    """A distribution table that is not allowed (exit 2): the message names the key, the value
    and the allowed range."""


def _number(table: dict, key: str, where: str) -> float:
    v = table.get(key)
    if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)):
        raise DistributionError.bad_value(f"{where}.{key}", v, "a finite number (SI)")
    return float(v)


@dataclass(frozen=True)
class Distribution:
    """``kind`` with its two parameters ``a``, ``b`` (normal: mean, std; lognormal: median,
    sigma_ln; uniform: low, high) and the truncation [``low``, ``high``] (±inf: none)."""

    kind: str
    a: float
    b: float
    low: float = -math.inf
    high: float = math.inf

    @property
    def support(self) -> tuple[float, float]:
        """(lowest, highest) value a sample can take (SI): the inverse CDF at U_MARGIN and
        1 − U_MARGIN (an untruncated normal reaches mean ± 7.94 std, a lognormal median ×/÷
        e^(7.94 sigma_ln))."""
        return float(self.ppf(0.0)), float(self.ppf(1.0))

    def _standard(self):
        """(centre, scale, transform) of the underlying normal: x = transform(centre + scale z)."""
        if self.kind == "normal":
            return self.a, self.b, lambda y: y, lambda x: x
        return math.log(self.a), self.b, np.exp, lambda x: np.log(x) if x > 0 else -math.inf

    def ppf(self, u) -> np.ndarray:
        """The inverse CDF at ``u`` ∈ [0, 1] (array), in SI units."""
        u = np.clip(np.asarray(u, dtype=float), U_MARGIN, 1.0 - U_MARGIN)
        if self.kind == "uniform":
            return self.a + u * (self.b - self.a)
        centre, scale, forward, inverse = self._standard()
        lo, hi = (ndtr((inverse(x) - centre) / scale) for x in (self.low, self.high))
        return forward(centre + scale * ndtri(lo + u * (hi - lo)))

    def describe(self) -> str:
        names = PARAMETERS[self.kind]
        text = f"{self.kind}({names[0]} = {self.a:g}, {names[1]} = {self.b:g})"
        if self.kind != "uniform" and (math.isfinite(self.low) or math.isfinite(self.high)):
            text += f" truncated to [{self.low:g}, {self.high:g}]"
        return text


def distribution_from_table(table, where: str) -> Distribution:
    """The Distribution of one ``[inputs.NAME]`` table (module docstring); ``where`` names it in
    messages (e.g. ``inputs.E``)."""
    if not isinstance(table, dict):
        raise DistributionError.bad_value(where, table, "a table with distribution and its parameters")
    kind = table.get("distribution")
    if kind not in PARAMETERS:
        raise DistributionError.bad_value(f"{where}.distribution", kind, f"one of {list(PARAMETERS)}")
    allowed = {"distribution", *PARAMETERS[kind], *(TRUNCATION if kind != "uniform" else ())}
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise DistributionError.bad_value(f"{where}.{unknown[0]}", table[unknown[0]],
                                            f"the keys of a {kind} distribution: {', '.join(sorted(allowed))}")
    a, b = (_number(table, k, where) for k in PARAMETERS[kind])
    low, high = (_number(table, k, where) if k in table else d for k, d in (("low", -math.inf), ("high", math.inf)))
    if kind == "uniform" and not a < b:
        raise DistributionError.bad_value(f"{where}.high", b, f"a number > low = {a:g}")
    if kind == "normal" and not b > 0:
        raise DistributionError.bad_value(f"{where}.std", b, "a number > 0")
    if kind == "lognormal":
        if not a > 0:
            raise DistributionError.bad_value(f"{where}.median", a, "a number > 0")
        if not b > 0:
            raise DistributionError.bad_value(f"{where}.sigma_ln", b, "a number > 0")
    if not low < high:
        raise DistributionError.bad_value(f"{where}.high", high, f"a number > low = {low:g}")
    d = Distribution(kind, a, b, low, high)
    if kind != "uniform":
        centre, scale, _, inverse = d._standard()
        mass = ndtr((inverse(high) - centre) / scale) - ndtr((inverse(low) - centre) / scale)
        if not mass > 1e-12:
            raise DistributionError.bad_value(f"{where}.low", low, f"a truncation [low, high] holding probability "
                                                                     f"> 1e-12 of {d.describe()} (it holds {mass:.3g})")
    return d
