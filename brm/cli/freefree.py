"""``python -m brm_dyn freefree``: the Eq 24–25 free-free roots over α from two modal files.

    python -m brm_dyn freefree --transmitter PATH --receiver PATH [--layout TOML]
                               [--alpha-points N] [--frequency-scale S] [--units SI]
                               [--interface-grid N] [--spoint-start M] [--interface-components ORDER]
                               [--dof-layout FILE.pch] [--damping-ratio ZETA] --out DIR

Each PATH is a modal-set JSON (``out/modal/transmitter.solid.json``), a collection
(``thesis.json``: its member named after the role is taken) or a Craig–Bampton file
(``.op4``, ``.dmig``/``.bdf``/``.pch``, ``.mat``; ``--units`` for a file that states none, A's
coordinates from the layout where the file has none). An OP4 or ``.mat`` without our ``DOFTAB``
(one NASTRAN wrote) takes its DOF table from ``--interface-grid``/``--spoint-start``/
``--interface-components`` (rows in NASTRAN's id order: A's six components together at A's id)
or from the ``EXTRN`` of ``--dof-layout FILE.pch``; both bodies' files use the same layout; an
OP4 with a ``.pch`` of its stem beside it reads that one. Two FE-like sets (coupling about A in
the body frame, six columns) run the FE case (``fe_case``: 6 rigid DOF at B*); two thesis
sets (about B*, rotations only) run the thesis case (``thesis_case``: the Figure 11 rigid
inertia). Writes ``DIR/freefree_<model>.csv`` and ``.png`` (``brm.report.freefree_output``, the
one home of that table, so the CSV is the pipeline's byte for byte) and
``DIR/freefree_<model>.md``, a short summary: the three replace their old versions together, whole or
not at all, under the lock of DIR (each a link into ``DIR/.freefree_<model>``, that model's
generation, swapped in one step: brm_kernel.atomic.output_set). ``--frequency-scale`` multiplies every ω as
``pipeline.py --frequency-scale`` does. ``--damping-ratio ZETA`` (FE sets) also writes
``DIR/freefree_<model>_damped.csv``: the damped roots with modal damping 2ζω on every body mode
(``brm_dyn.freefree.eigen.damped_free_free_roots``), per angle the natural frequency |s|/2π (Hz)
and the damping ratio −Re s/|s| of each root; the undamped table is unchanged.

Layering: this module and ``brm_dyn/__main__.py`` are command-line entry points, i.e. the
application layer; the rest of ``brm_dyn`` imports neither ``brm.report`` nor ``fem``.

Exit codes: 0 success; 1 a self-check of the solve failed (files written, the summary says
which); 2 bad input (one line naming the option, file or key); 74 a file could not be read or
written; 70 internal error (one line naming the log file with the traceback) — the contract
of ``brm_kernel.cli``.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

from brm_dyn.freefree.fe_case import N_RIGID, fe_free_free, fe_system
from brm_dyn.freefree.eigen import damped_free_free_roots, default_alpha_grid, self_checks
from brm_dyn.spacecraft.layout import BODIES, load_layout
from brm_dyn.freefree.thesis_case import thesis_free_free
from brm.report.freefree_output import plot_frequencies, write_frequency_csv
from modal_data import ModalDataError
from brm.cli.common import bad_option, run_in_directory
from brm_kernel.atomic import output_set
from brm_kernel.cli import EXIT_CHECK_FAILED, EXIT_OK
from modal_data.formats import add_layout_options, layout_from_options, read_set
from modal_data.modal_set import FREQUENCY_SCALE_ALLOWED, frequency_scale_ok


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of the subcommand (module doc)."""
    for body in BODIES:
        p.add_argument(f"--{body}", required=True, metavar="PATH", help=f"the {body}'s modal file")
    p.add_argument("--layout", help="layout TOML (default: brm_dyn/data/default_layout.toml)")
    p.add_argument("--alpha-points", type=int, dest="alpha_points", default=None,
                   help="gimbal angles on [0, π] (default 181)")
    p.add_argument("--frequency-scale", type=float, dest="frequency_scale", default=1.0,
                   help="multiply every modal ω by S (default 1)")
    p.add_argument("--units", metavar="NAME", help="unit system of a Craig–Bampton file that states none: SI, mm-t-s "
                                                   "or in-lbf-s (converted to SI on reading)")
    add_layout_options(p, reading=True)
    p.add_argument("--damping-ratio", type=float, dest="damping_ratio", default=None, metavar="ZETA",
                   help="also write the damped roots with modal damping ζ on every body mode, 0 <= ζ < 1 "
                        "(FE sets; freefree_<model>_damped.csv)")
    p.add_argument("--out", required=True, help="output directory (created if missing)")


def _case(sets: dict) -> str:
    points = {sets[b].coupling.point for b in BODIES}
    if points == {"A"}:
        return "fe"
    if points == {"B*"}:
        return "thesis"
    raise ModalDataError("coupling.point", f"is {sorted(points)} for the two sets; allowed: both 'A' (FE sets) or "
                                           "both 'B*' (thesis sets)")


def solve(args):
    """(label, result, sets, case) of the free-free problem the arguments describe."""
    if not frequency_scale_ok(args.frequency_scale):
        raise ModalDataError("--frequency-scale", f"{args.frequency_scale!r} is not allowed; allowed: "
                                                  f"{FREQUENCY_SCALE_ALLOWED}")
    layout = load_layout(args.layout)
    alpha = default_alpha_grid() if args.alpha_points is None else default_alpha_grid(args.alpha_points)
    dof_layout = layout_from_options(args)
    sets = {b: read_set(getattr(args, b), body=b, units=args.units, point_a=layout.placement(b).attachment_m,
                        dof_layout=dof_layout) for b in BODIES}
    for b, s in sets.items():
        if s.body != b:
            raise ModalDataError("body", f"the file given as --{b} holds the set {s.name!r} of body {s.body!r}",
                                 file=getattr(args, b))
    sets = {b: s.with_frequency_scale(args.frequency_scale) if args.frequency_scale != 1.0 else s
            for b, s in sets.items()}
    case = _case(sets)
    models = {sets[b].model for b in BODIES}
    label = models.pop() if len(models) == 1 else "-".join(sets[b].model for b in BODIES)
    if case == "fe":
        return label, fe_free_free(sets, layout, alpha), sets, case
    return label, thesis_free_free(alpha, layout=layout, sets=sets), sets, case


def summary(label: str, result, sets: dict, case: str, checks: list) -> str:
    """The Markdown summary: inputs, the roots at α = 0 and the extremes over α, the checks."""
    f0 = result.frequencies_hz[0]
    real = ~result.unstable
    lines = [f"# Free-free roots over α: {label}", "",
             f"Case: {'FE (6 rigid DOF at B*)' if case == 'fe' else 'thesis (3 rotations at B*, Figure 11 inertia)'}; "
             f"{result.alpha_rad.size} angles on [{np.degrees(result.alpha_rad[0]):g}°, "
             f"{np.degrees(result.alpha_rad[-1]):g}°].", ""]
    for b in BODIES:
        s = sets[b]
        lines.append(f"- {b}: `{s.name}` (source {s.source}), {s.n_modes} modes, "
                     f"{s.frequencies_hz[0]:.6g}–{s.frequencies_hz[-1]:.6g} Hz")
    lines += ["", f"Elastic roots at α = {np.degrees(result.alpha_rad[0]):g}° (Hz, rad/s; `j` = imaginary):", "",
              "| root | f (Hz) | ω (rad/s) | min f over α (Hz) | max f over α (Hz) |", "|---|---|---|---|---|"]
    fr = np.where(real, result.frequencies_hz.real, np.nan)
    for k, f in enumerate(f0):
        w = result.omega_rad_s[0, k]
        cell = (f"{f.imag:.6g}j", f"{w.imag:.6g}j") if result.unstable[0, k] else (f"{f.real:.6g}", f"{w.real:.6g}")
        lo, hi = (np.nanmin(fr[:, k]), np.nanmax(fr[:, k])) if real[:, k].any() else (np.nan, np.nan)
        lines.append(f"| {k + 1} | {cell[0]} | {cell[1]} | {lo:.6g} | {hi:.6g} |")
    lines += ["", "Self-checks:", ""]
    lines += [f"- {c['check']}: {c['value']:.3g} (limit {c['limit']:g}) {'PASS' if c['passed'] else 'FAIL'}"
              for c in checks]
    return "\n".join(lines) + "\n"


def run(args, out: Path) -> int:
    """Solve and write into the locked directory ``out``; returns the exit code."""
    label, result, sets, case = solve(args)
    checks = self_checks(result)
    stem = f"freefree_{label}"
    entries = (f"{stem}.csv", f"{stem}.png", f"{stem}.md") + ((f"{stem}_damped.csv",) if args.damping_ratio is not None
                                                              else ())
    with output_set(out, f".{stem}", entries) as g:
        write_frequency_csv(result, g / f"{stem}.csv")
        plot_frequencies(result, g / f"{stem}.png", title=f"Free-free {label}",
                         reference_hz={f"{b} cantilever": sets[b].frequencies_hz for b in BODIES})
        (g / f"{stem}.md").write_text(summary(label, result, sets, case, checks))
        if args.damping_ratio is not None:
            _damped_csv(args, sets, case, result, g / f"{stem}_damped.csv")
    print(f"free-free: {out / f'freefree_{label}.csv'}")
    failed = [c["check"] for c in checks if not c["passed"]]
    if failed:
        print("self-check failed: " + ", ".join(failed), file=sys.stderr)
        return EXIT_CHECK_FAILED
    return EXIT_OK


def _damped_csv(args, sets: dict, case: str, result, path: Path) -> None:
    """The damped roots over the same angles (module doc), one row per angle."""
    if case != "fe":
        raise ModalDataError("--damping-ratio", "applies to FE sets (coupling about A); these are thesis sets")
    if not (np.isfinite(args.damping_ratio) and 0.0 <= args.damping_ratio < 1.0):
        raise bad_option("--damping-ratio", args.damping_ratio, "a modal ζ, 0 <= ζ < 1")
    _, M, K, _ = fe_system(sets, load_layout(args.layout), result.alpha_rad)
    roots = damped_free_free_roots(M, K, N_RIGID, result.alpha_rad, args.damping_ratio)
    n = roots.natural_hz.shape[1]
    columns = ["alpha_deg", "modal_damping_ratio", *(f"f{k + 1}_hz" for k in range(n)),
               *(f"zeta{k + 1}" for k in range(n))]
    rows = np.column_stack([np.degrees(roots.alpha_rad), np.full(roots.alpha_rad.size, roots.damping_ratio),
                            roots.natural_hz, roots.zeta])
    path.write_text(",".join(columns) + "\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in rows) + "\n")


def main(args) -> int:
    """Run with parsed ``args`` in the locked ``--out``; the exit code of the module doc
    (``brm_kernel.cli.run_cli``)."""
    return run_in_directory("brm_dyn freefree", args.out, lambda out: run(args, out))
