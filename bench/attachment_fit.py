"""Speed of the attachment fit (brm.studies.attachment_fit) on the hex20 transmitter.

1. Per evaluation, against a baseline in the same script: the fit's full evaluation (K and M
   assembled once, the fill ordering of K + K_s reused, only the springs re-integrated) vs a
   naive one (mesh, assembly and ordering redone for every patch), and one evaluation of the
   reduced model (fem.reduced, a basis of the springs-free modes and one checked patch), on the
   ``level`` mesh.
2. The whole fit at ``level`` (starts on coarse, polish on ``level``, the comparison re-solve, the
   sensitivity, the clamped rectangle) twice in one run: every objective evaluation a full solve
   (old, ``fit(reduced=False)``), then on the reduced model (new): time, full solves and
   reduced evaluations per mesh, the reduced model's checks, both results and their difference.

Measured 2026-12-21 on the shared 2-core machine under heavy load (load average 11–15, other
sessions running), SuperLU (no MKL, no CHOLMOD):
- ``coarse``: old 119.7 s with 165 objective full solves, new 52.5 s with 11 (9 checks on coarse,
  the springs-free solve, 1 on default): 2.28×; the objective's own work 98.8 s → 22.2 s (285
  reduced evaluations, 0.02–0.06 s each as the basis grows to 241 vectors). Optimum wall z
  0.000–2.216 m both, w 206.17° → 206.14°, k 4.167e6 → 4.168e6 N/m³, RMS coarse 4.362 % both,
  default 4.374 → 4.373 %; mode tables within 0.008 %; reduced error at the optimum 2.8e-7.
- ``default``: old 522.5 s with 180 objective full solves (148 coarse, 31 default, 1 fine), new
  233.4 s with 14 (9 coarse, 2 default, 1 fine, 2 springs-free): 2.24×; the objective's work
  385 s → 53 s plus the two springs-free solves; the rest of the new fit is the fixed full solves (the fine re-solve 58 s, the
  clamped rectangle on default and fine, the base clamp, the ten modes at the optimum). Optimum
  wall z 0.000–2.214 m both, w 206.65° → 206.63°, k 4.172e6 N/m³ both, RMS default 4.376 %, fine
  4.377 % both; mode tables within 0.006 %; reduced error at the optimum on default 1.2e-6.
  Per default evaluation: full 9.8 s, rebuilt 14.4 s, reduced 0.046 s.
Earlier (2026-12-15, PARDISO, load 7–9): per default evaluation 1.99 s reusing K, M and the
ordering against 2.82 s rebuilding them; MKL at one thread 0.63 s against 1.41 s at two. The clamp
limit (``coarse auto 12``, k = 1e12 N/m³ held): best RMS 13.3 % on coarse with mode 3 a bending
mode (torsion share 0.0005), 21.3 % when re-solved on default: no clamped patch found reproduces
Figure 12, and a narrow clamped strip is not mesh-converged.

Prints; asserts nothing. Usage: python bench/attachment_fit.py [default|coarse|fine] [method] [log10 k]
(method: a fem.solver factorization method for the per-evaluation timing, default ``auto``;
log10 k: hold the springs at that stiffness instead of fitting it, e.g. 12 for the clamp limit).

3. ``python bench/attachment_fit.py --against TREE [level] [rounds]``: the reduced fit as the
   pipeline runs it, ``rounds`` times (default 1) alternately in a child process on the source
   tree TREE (e.g. a checkout of main, the baseline) and here: wall and process CPU time of
   each, its work on the SuperLU path (nested dissections, factorizations, solve calls and
   columns), and the largest relative difference of the optimum and of every number and
   frequency of the fit's tables (modes, rigid, base, prediction, sensitivity, starts).
   2026-12-21, shared machine, SuperLU, default, 3 rounds against main (8cadd0d): process CPU
   median 23.99 -> 21.98 s (rounds 1.0-7.0 s apart); nested dissections 8 -> 3, factorizations
   17 both, solve calls 259 -> 230 (1708 -> 1534 columns); x bit-identical, every table's
   frequencies within 1.2e-13 (docs/MEASUREMENTS.md). Session 7 (start blocks from another mesh's
   or the last solve's modes), 3 rounds against main (9533041), heavily shared: CPU medians 26.81
   -> 24.66 s; solve calls 230 -> 207 (1534 -> 1396 columns); x within 7.9e-7, every table's
   frequencies within 2.5e-10.
"""

import os
import pickle
import subprocess
import sys
import tempfile
import time

import numpy as np
import pandas as pd

from brm.studies import attachment_fit as af
from fem.body import transmitter
from fem.model import build_model
from fem.modes import cantilever_modes
from fem.solver import available_methods, fill_ordering
from brm_kernel.thesis import FIGURE12_NASTRAN_HZ

N_EVAL = 4


def per_evaluation(level: str, method: str) -> None:
    body = transmitter()
    xs = [np.array([1.05 + 0.01 * i, 2.3, 206.0, 6.62]) for i in range(N_EVAL)]
    t0 = time.perf_counter()
    for x in xs:
        cantilever_modes(build_model(body, af.MODEL, level), af.patch_of(x), af.N_SOLVED, factor_method=method)
    naive = (time.perf_counter() - t0) / N_EVAL
    model = build_model(body, af.MODEL, level)
    ordering = fill_ordering(model.K, method, model.dofs_per_node)
    t0 = time.perf_counter()
    for x in xs:
        cantilever_modes(model, af.patch_of(x), af.N_SOLVED, factor_method=method, ordering=ordering)
    reuse = (time.perf_counter() - t0) / N_EVAL
    red = af.ReducedEvaluator.on(af.Evaluator(model, np.ones(af.N_TARGET), level, ordering=ordering))
    red.check(xs[0])
    t0 = time.perf_counter()
    for x in xs[1:]:
        red.modes(x)
    reduced = (time.perf_counter() - t0) / (N_EVAL - 1)
    print(f"{level} ({model.n_dof} DOF, {method}): per evaluation {reuse:.3f} s reusing K, M and the ordering; "
          f"{naive:.3f} s rebuilding them (ratio {naive / reuse:.2f}); {reduced:.4f} s on the reduced model "
          f"({red.basis.size} vectors; ratio {reuse / reduced:.0f})")


def whole_fit(level: str, log10_stiffness: float | None = None) -> None:
    """The whole fit twice in this run: every evaluation a full solve (old), then the reduced
    objective (new); the full solves and time per mesh, and how far the results differ."""
    out = {}
    for name, reduced in (("old (full solves)", False), ("new (reduced model)", True)):
        t0 = time.perf_counter()
        res = af.fit(transmitter(), FIGURE12_NASTRAN_HZ["transmitter"], level, log10_stiffness=log10_stiffness,
                     reduced=reduced)
        total = time.perf_counter() - t0
        out[name] = (res, total)
        print(f"{name}: fit at {level} {total:.1f} s in all; x = {np.round(res.x, 4)}")
        for label, ev in res.evaluators.items():
            print(f"  {label:8s} {ev.n_evaluations:4d} objective full solves {ev.seconds:7.1f} s")
        for label, ev in res.reduced.items():
            print(f"  {label:8s} {ev.n_evaluations:4d} reduced evaluations {ev.seconds:7.1f} s, basis {ev.basis.size} "
                  f"vectors from {ev.basis.full_solves} full solves (incl. the springs-free one)"
                  + (f"; error at the optimum {ev.error_at(res.x):.1e}" if label == level else ""))
            print(pd.DataFrame(ev.checks).to_string(index=False))
        print(res.starts.to_string(index=False))
        print(res.modes.to_string(index=False))
        print(res.sensitivity.to_string(index=False))
    (old, t_old), (new, t_new) = out.values()
    lo = {k: max(0.0, r["x"][0] - 0.5 * r["x"][1]) for k, (r, _) in out.items()}
    hi = {k: min(r["body"].length, r["x"][0] + 0.5 * r["x"][1]) for k, (r, _) in out.items()}
    for k, (r, _) in out.items():
        m = r["modes"]
        rms = m.groupby("mesh", sort=False)["rms_pct"].first().round(3).to_dict()
        print(f"{k}: wall z {lo[k]:.3f}-{hi[k]:.3f} m, w {r['x'][2]:.2f} deg, k {10 ** r['x'][3]:.4g} N/m3, RMS {rms}")
    df = (new.modes["our_hz"] / old.modes["our_hz"] - 1).abs().max()
    n_old = sum(ev.n_evaluations for ev in old.evaluators.values())
    n_new = sum(ev.n_evaluations for ev in new.evaluators.values()) + len(new.reduced)
    print(f"old {t_old:.1f} s, {n_old} objective full solves; new {t_new:.1f} s, {n_new} full solves "
          f"(incl. {len(new.reduced)} springs-free); ratio {t_old / t_new:.2f}; largest frequency difference of the "
          f"two optima's mode tables {100 * df:.3f} %")


TABLES = ("starts", "modes", "sensitivity", "rigid", "extent", "base", "prediction")


class _CountedLU:
    """A SuperLU factor counting its solves' right-hand sides (the work beside the factorizations)."""

    def __init__(self, lu, work):
        self.lu, self.work = lu, work

    def solve(self, b, *args):
        self.work["solved columns"] += 1 if b.ndim == 1 else b.shape[1]
        self.work["solve calls"] += 1
        return self.lu.solve(b, *args)


def timed_fit(level: str) -> dict:
    """The reduced fit at ``level`` as the pipeline runs it: its wall and process CPU time (s),
    its optimum, reduced error and tables, and its work on the SuperLU path: nested dissections,
    factorizations (and their DOF), solve calls and solved columns."""
    import scipy.sparse.linalg as spla

    import fem.solver

    work = dict.fromkeys(("nested dissections", "factorizations", "factorized DOF", "solve calls",
                          "solved columns"), 0)
    splu, dissect = spla.splu, fem.solver.nested_dissection

    def counted_splu(a, *args, **kw):
        work["factorizations"] += 1
        work["factorized DOF"] += a.shape[0]
        return _CountedLU(splu(a, *args, **kw), work)

    def counted_dissection(graph):
        work["nested dissections"] += 1
        return dissect(graph)

    spla.splu, fem.solver.nested_dissection = counted_splu, counted_dissection
    try:
        w0, c0 = time.perf_counter(), time.process_time()
        res = af.fit(transmitter(), FIGURE12_NASTRAN_HZ["transmitter"], level)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    finally:
        spla.splu, fem.solver.nested_dissection = splu, dissect
    return {"wall": wall, "cpu": cpu, "work": work, "x": res.x, "reduced_error": res.reduced_error,
            **{t: getattr(res, t) for t in TABLES}}


def _largest_difference(a: dict, b: dict) -> dict:
    """Per table: the largest relative difference of its numeric columns and of its frequencies
    (and of x), b against a."""
    out = {"x": float(np.max(np.abs(b["x"] / a["x"] - 1)))}
    for t in TABLES:
        num = [c for c in a[t].columns if a[t][c].dtype.kind == "f"]
        x, y = a[t][num].to_numpy(float), b[t][num].to_numpy(float)
        rel = np.abs(y - x) / np.maximum(np.abs(x), 1e-300)
        out[t] = float(np.nanmax(np.where(x == y, 0.0, rel)))
        if "our_hz" in a[t]:
            out[t + " (Hz)"] = float(np.max(np.abs(b[t]["our_hz"] / a[t]["our_hz"] - 1)))
        same = [c for c in a[t].columns if a[t][c].dtype.kind not in "f"]
        if not a[t][same].equals(b[t][same]):
            out[t + " (labels differ)"] = 1.0
    return out


def against(tree: str, level: str, rounds: int) -> None:
    """The fit on ``tree`` (a child process with PYTHONPATH=tree) and here, alternately."""
    runs = {"baseline": [], "this tree": []}
    for _ in range(rounds):
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "fit.pkl")
            subprocess.run([sys.executable, __file__, "--child", level, out], check=True,
                           env={**os.environ, "PYTHONPATH": os.path.abspath(tree)})
            with open(out, "rb") as f:
                runs["baseline"].append(pickle.load(f))
        runs["this tree"].append(timed_fit(level))
        for k, v in runs.items():
            print(f"{k:9s}: wall {v[-1]['wall']:6.2f} s, process CPU {v[-1]['cpu']:6.2f} s", flush=True)
    base, new = runs["baseline"][0], runs["this tree"][0]
    for k, v in runs.items():
        print(f"{k:9s} median: wall {np.median([r['wall'] for r in v]):.2f} s, process CPU "
              f"{np.median([r['cpu'] for r in v]):.2f} s; x = {v[0]['x']}, reduced error {v[0]['reduced_error']:.2e}")
        print(f"          work: {v[0]['work']}")
    cpu = [np.median([r["cpu"] for r in v]) for v in runs.values()]
    print(f"process CPU this tree / baseline: {cpu[1] / cpu[0]:.3f} ({cpu[0] - cpu[1]:+.2f} s saved)")
    print("largest relative difference, this tree against the baseline:")
    for k, v in _largest_difference(base, new).items():
        print(f"  {k:17s} {v:.2e}")
    for t in ("modes", "rigid", "base", "prediction"):
        print(f"{t}: baseline / this tree\n{base[t].to_string(index=False)}\n{new[t].to_string(index=False)}")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--child"]:
        with open(sys.argv[3], "wb") as f:
            pickle.dump(timed_fit(sys.argv[2]), f)
        sys.exit(0)
    if sys.argv[1:2] == ["--against"]:
        against(sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else "default",
                int(sys.argv[4]) if len(sys.argv) > 4 else 1)
        sys.exit(0)
    lvl = sys.argv[1] if len(sys.argv) > 1 else "default"
    meth = sys.argv[2] if len(sys.argv) > 2 else "auto"
    print(f"factorizations here: {available_methods()}")
    fixed = float(sys.argv[3]) if len(sys.argv) > 3 else None
    per_evaluation(lvl, meth)
    whole_fit(lvl, fixed)
