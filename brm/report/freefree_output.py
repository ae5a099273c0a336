"""CSV table and plot of free-free roots over the gimbal angle (any FreeFreeResult).

CSV: one row per angle; columns alpha_rad, alpha_deg, f1_hz … fN_hz (elastic roots in the
result's order, λ ascending; an imaginary root is written as e.g. ``0.0123j`` — its |ω|/2π
with a ``j`` — never as 0 or NaN), then the flags m_positive_definite,
n_negative_m_eigenvalues, min_m_eigenvalue, n_unstable, rigid_ok, method, max_residual.
Plot: frequency (Hz) against α (deg), one curve per elastic mode, rigid modes left out,
imaginary roots left out and counted in the title (PNG through matplotlib's Figure, no pyplot).
"""

import csv
import os
from pathlib import Path

import numpy as np

from brm_dyn.freefree.eigen import FreeFreeResult

FLAG_COLUMNS = ("m_positive_definite", "n_negative_m_eigenvalues", "min_m_eigenvalue", "n_unstable",
                "rigid_ok", "method", "max_residual")


def _freq_cell(f: complex) -> str:
    return f"{f.imag:.9g}j" if f.imag != 0.0 else f"{f.real:.9g}"


def write_frequency_csv(result: FreeFreeResult, path) -> Path:
    """Write the CSV described in the module docstring; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    f = result.frequencies_hz
    n = f.shape[1]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["alpha_rad", "alpha_deg"] + [f"f{k + 1}_hz" for k in range(n)] + list(FLAG_COLUMNS))
        for i, a in enumerate(result.alpha_rad):
            w.writerow([f"{a:.12g}", f"{np.degrees(a):.9g}"] + [_freq_cell(v) for v in f[i]]
                       + [bool(result.m_positive_definite[i]), int(result.n_negative_m_eigenvalues[i]),
                          f"{result.min_m_eigenvalue[i]:.9g}", int(result.n_unstable[i]),
                          bool(result.rigid_ok[i]), str(result.method[i]),
                          "not computed" if result.max_residual is None else f"{result.max_residual[i]:.3g}"])
    return path


def plot_frequencies(result: FreeFreeResult, path, title: str = "Free-free frequencies",
                     reference_hz: dict | None = None) -> Path:
    """PNG of f (Hz) vs α (deg) for the real elastic roots (module docstring); ``reference_hz``
    ({label: frequencies}, e.g. each body's cantilever modes) is drawn as dotted lines at the
    right edge, for comparison."""
    from matplotlib.figure import Figure  # on use: importing the CSV writer loads no matplotlib

    if isinstance(path, (str, os.PathLike)):  # else a binary file object
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
    f = np.where(result.unstable, np.nan, result.frequencies_hz.real)  # imaginary: not drawn
    fig = Figure(figsize=(8, 5))
    ax = fig.subplots()
    ax.plot(np.degrees(result.alpha_rad), f, lw=1.2)
    n_imag = int(result.unstable.any(axis=0).sum())
    suffix = f" ({n_imag} imaginary roots not drawn)" if n_imag else ""
    ax.set(xlabel="gimbal angle α (deg)", ylabel="frequency (Hz)",
           title=f"{title}: {f.shape[1]} elastic modes, {result.n_rigid} rigid omitted{suffix}")
    for (label, freqs), style in zip((reference_hz or {}).items(), ("k:", "r:", "b:", "g:")):
        ax.hlines(freqs, 180.0, 186.0, colors=style[0], linestyles="dotted", lw=1.5,
                  label=f"{label} ({len(freqs)} modes)")
    if reference_hz:
        ax.legend(fontsize=8, loc="upper left")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120, metadata={"Software": None})
    return path
