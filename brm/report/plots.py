"""PNG figures of the report (matplotlib, deterministic: no timestamps).

Figures are built with ``matplotlib.figure.Figure``, which renders PNG through Agg without
pyplot, so importing or calling this module never switches the caller's backend.
"""

from itertools import cycle

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

SAVE = {"dpi": 110, "metadata": {"Software": None}}


def mode_shapes(modal_set, path, n: int = 6):
    """The first ``n`` cantilever modes of an FE set drawn on its mesh: outer-wall nodes
    (every node for the beam) displaced by the translations, coloured by |u|, scaled so the
    largest displacement is 15 % of the length. Base face at the bottom (z = 0, clamped)."""
    shapes = modal_set.shapes
    pts = shapes.points
    r = np.hypot(pts[:, 0], pts[:, 1])
    keep = r >= r.max() - 1e-6 * max(r.max(), 1.0) if r.max() > 0 else np.ones(len(pts), bool)
    length = modal_set.geometry["length"]
    n = min(n, modal_set.n_modes)
    fig = Figure(figsize=(3.4 * min(n, 3), 4.2 * ((n + 2) // 3)))
    for k in range(n):
        u = shapes.phi_E[k, :, :3]
        mag = np.linalg.norm(u, axis=1)
        p = pts + u * (0.15 * length / max(mag.max(), 1e-300))
        ax = fig.add_subplot((n + 2) // 3, min(n, 3), k + 1, projection="3d")
        ax.scatter(p[keep, 0], p[keep, 1], p[keep, 2], c=mag[keep], s=4, cmap="viridis")
        if shapes.cell_type == "line":
            ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "k--", lw=0.8)
        ax.set_title(f"mode {k + 1}: {modal_set.frequencies_hz[k]:.3f} Hz\n{modal_set.mode_types[k]}", fontsize=9)
        ax.set_box_aspect((1, 1, 1.6))
        ax.set_xlabel("t1 (m)", fontsize=7)
        ax.set_ylabel("t2 (m)", fontsize=7)
        ax.set_zlabel("t3 (m)", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.view_init(elev=18, azim=-60)
    fig.suptitle(f"{modal_set.name}: cantilever modes (clamped at A, base face)", fontsize=10)
    # fixed margins (inches): tight_layout would draw every 3D axes once more to measure it
    h = fig.get_figheight()
    fig.subplots_adjust(left=0.01, right=0.96, bottom=0.55 / h, top=1 - 0.55 / h, wspace=0.12, hspace=0.22)
    fig.savefig(path, **SAVE)
    return path


def coupling_series(comparisons: dict) -> dict:
    """{label: row norms ‖M_AEO,k,rot‖ (kg^½·m) of the first five modes}: Figure 14 (shared by
    both bodies) first, then each FE model per body ({model: CouplingComparison})."""
    first = next(iter(comparisons.values()))
    series = {"Figure 14 (both bodies)": np.linalg.norm(first.thesis_M_AEO, axis=1)}
    for model, c in comparisons.items():
        for body, fe in c.fe_M_AEO.items():
            series[f"{body} {model}"] = np.linalg.norm(fe, axis=1)
    return series


def tracked_curves(hz, ids, trusted):
    """Per tracked mode id k (ascending): (k, columns, f, ok) with ``columns`` (n_α,) its sort
    index at each angle, ``f`` its frequency and ``ok`` whether converged there (arrays as
    :func:`tracked_frequencies` takes them)."""
    rows = np.arange(hz.shape[0])
    for k in np.unique(ids):
        col = np.argmax(ids == k, axis=1)  # each id appears once per angle
        yield int(k), col, hz[rows, col], trusted[rows, col]


def coupling_bars(comparisons: dict, path):
    """Row norms ‖M_AEO,k,rot‖ (rx ry rz at B*, α = 0) of the first five modes: each FE model
    per body beside Figure 14, log scale (kg^½·m; the thesis prints kg·m²)."""
    fig = Figure(figsize=(8, 4.5))
    ax = fig.subplots()
    modes = np.arange(1, 6)
    series = coupling_series(comparisons)
    width = 0.8 / len(series)
    for i, (lab, v) in enumerate(series.items()):
        ax.bar(modes + (i - (len(series) - 1) / 2) * width, v, width, label=lab)
    ax.set_yscale("log")
    ax.set(xlabel="mode", ylabel="‖M_AEO row (rx, ry, rz)‖ at B* (kg^½·m)",
           title="Rigid-elastic coupling: FE (computed) vs Figure 14 (chosen by hand)")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, **SAVE)
    return path


def tracked_frequencies(alpha_deg, hz, ids, labels: dict, trusted, path, title: str):
    """Free-free roots over α drawn by tracked mode id (brm_dyn.freefree.tracking), not by sort order:
    ``hz``, ``ids``, ``trusted`` (n_α, n) in sort order, ``labels`` {id: text}. A mode is a solid
    line where its root is converged (``trusted``) and a thin grey dotted line where it is not;
    the legend names the modes converged somewhere."""
    fig = Figure(figsize=(9, 5.5))
    ax = fig.subplots()
    colours = cycle(np.vstack([colormaps[c].colors for c in ("tab20", "tab20b", "tab20c")]))
    for k, _, f, ok in tracked_curves(hz, ids, trusted):
        ax.plot(alpha_deg, np.where(ok, np.nan, f), ls=":", lw=0.8, color="0.6")
        if ok.any():
            ax.plot(alpha_deg, np.where(ok, f, np.nan), lw=1.5, color=next(colours), label=f"{k}: {labels[int(k)]}")
    ax.set(xlabel="gimbal angle α (deg)", ylabel="frequency (Hz)", title=title)
    if trusted.any():
        ax.legend(fontsize=6, loc="center left", bbox_to_anchor=(1.0, 0.5), title="mode id (converged)",
                  title_fontsize=7)
    else:  # an empty legend would hide that nothing on this plot is converged
        ax.text(0.5, 0.5, "no root converged to the stated limit", transform=ax.transAxes,
                ha="center", va="center", color="0.3")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, **SAVE)
    return path
