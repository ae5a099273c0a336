"""CSV and plot of a sweep table (brm_dyn.sweeps.sweep), one pair per thesis figure.

CSV ``sweep_fig<table>.csv``: one row per case, the columns of ``brm_dyn.sweeps.sweep.sweep_table``
(SI units in the names: gain_N_m, time_constant_s, rate_error_rad_s, angle_error_rad, …;
compensator ω (rad/s) and ζ '/'-joined in series order; thesis_* the printed row, empty where
it prints nothing; status stable | unstable | failed with the reason).
PNG ``sweep_fig<table>.png``: rate error and the t2-axis pointing error at the end (the measure
the thesis's angle column matches, brm_dyn.simulation.engagement.FiguresOfMerit) against the gain, log–log,
one colour per modal set (filled: stable, ×: unstable, at the value where the run ended),
the thesis's printed points as black stars (open: the rows it calls unstable), and the linear
closed-loop model's critical gain (column linear_critical_gain_N_m) of each modal set as a dashed
vertical line where it is finite; the title names the sets whose linear loop has none below
1e11 N·m. Failed cases are not drawn; the title counts them. Both files replaced whole or not
at all.
"""

from pathlib import Path

import numpy as np
import pandas as pd

from brm_dyn.sweeps.sweep import STATUSES
from brm_kernel.atomic import staged_files

PANELS = (("rate_error_rad_s", "thesis_rate_error_rad_s", "max |ω_c − ω|, last 1 s (rad/s)"),
          ("t2_pointing_error_rad", "thesis_angle_error_rad", "t2-axis pointing error at the end (rad)"))


def file_names(table: str) -> tuple[str, str]:
    return f"sweep_fig{table}.csv", f"sweep_fig{table}.png"


def _plot(df: pd.DataFrame, table: str, path: Path) -> None:
    import matplotlib
    from matplotlib.figure import Figure  # renders PNG through Agg; the caller's backend is left alone

    fig = Figure(figsize=(12, 4.8))
    axes = fig.subplots(1, 2)
    colours = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    sets = list(dict.fromkeys(df["modal_set"]))
    for ax, (ours, theirs, ylabel) in zip(axes, PANELS):
        for j, name in enumerate(sets):
            rows, c = df[df["modal_set"] == name], colours[j % len(colours)]
            for status, marker in (("stable", "o"), ("unstable", "x")):
                r = rows[(rows["status"] == status) & (rows[ours] > 0)]
                ax.scatter(r["gain_N_m"], r[ours], marker=marker, color=c, s=30,
                           label=f"{name}: {status}" if len(r) else None)
            k_crit = np.unique(rows["linear_critical_gain_N_m"].to_numpy(float))
            for n, k in enumerate(k_crit[np.isfinite(k_crit)]):
                ax.axvline(k, color=c, ls="--", lw=1.0, label=None if n else f"{name}: linear K_crit")
        th = df.drop_duplicates(["gain_N_m", "compensator", "omega_z", "omega_p", "zeta_z", "zeta_p"])
        th = th[th[theirs] > 0]
        for status, fill in (("stable", "k"), ("unstable", "none")):
            r = th[th["thesis_status"] == status]
            ax.scatter(r["gain_N_m"], r[theirs], marker="*", s=90, facecolors=fill, edgecolors="k",
                       label=f"thesis Figure {table}: {status}" if len(r) else None)
        ax.set(xscale="log", yscale="log", xlabel="PD gain k (N·m)", ylabel=ylabel)
        ax.grid(True, which="both", alpha=0.3)
    n_failed = int((df["status"] == "failed").sum())
    no_limit = [name for name in sets if np.isposinf(df.loc[df["modal_set"] == name, "linear_critical_gain_N_m"]).all()]
    fig.suptitle(f"Figure {table} rerun: {len(df)} cases" + (f", {n_failed} failed (not drawn)" if n_failed else "")
                 + (f"; linear loop stable to 1e11 N·m: {', '.join(no_limit)}" if no_limit else ""), fontsize=10)
    axes[0].legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=120, metadata={"Software": None})


def write_sweep(df: pd.DataFrame, table: str, out_dir) -> tuple[Path, Path]:
    """Write the table's CSV and PNG (module docstring) into ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    csv_name, png_name = file_names(table)
    with staged_files(out_dir) as stage:
        stage(csv_name, df.to_csv(index=False).encode())
        stage(png_name, writer=lambda tmp: _plot(df, table, tmp))
    return out_dir / csv_name, out_dir / png_name


def status_summary(df: pd.DataFrame) -> pd.DataFrame:
    """Case counts by modal set and status (stable, unstable, failed)."""
    counts = df.groupby(["modal_set", "status"], sort=False).size().unstack(fill_value=0)
    return counts.reindex(columns=list(STATUSES), fill_value=0).astype(np.int64)
