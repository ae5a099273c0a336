"""Which attachment reproduces NASTRAN's Figure 12? Model updating of a spring-supported side
patch on the hex20 solid, with the mesh error at the optimum and the sensitivity of the fit.

Figure 12 lists ten cantilever frequencies of the transmitter; the thesis does not say how the
tube was held. Its text (II.C.1.c) names the mode types: "the first two modes are bending modes
about the x and y-axis respectively. The third mode is a twisting mode about the z-axis. The
fourth and fifth modes are combinations of these effects." A base clamp gives a degenerate
bending pair (12.3 Hz) and torsion at 25.4 Hz, so the thesis's model was held otherwise.

The model fitted here is an :class:`fem.attachment.ElasticPatch`: a rectangle of outer wall
(axial centre z_c and length ℓ in m, angular width w in deg, azimuth 0) on translational springs
of stiffness k (N/m³, fitted as log10 k) to A. Its stiffness is integrated exactly over the part
of each wall face inside the rectangle, so the frequencies are continuous in all four parameters
on a fixed mesh: K and M are assembled once per mesh and only the springs change per evaluation.
A clamped (rigid) patch is the limit k → ∞.

Objective (least squares): the five frequency residuals f_k/f_Figure12,k − 1 (k = 1..5, in
order) and, for the three modes whose type the text names, TYPE_WEIGHT × (1 − share), where the
share is the fraction of the mode's effective mass (about the centre of mass, as
:func:`modal_data.mode_types.classify_modes` computes it) in the named group: bending (t1 or t2) for modes 1
and 2, torsion (rz) for mode 3. A share is continuous where a hard type label would flip between
meshes on a mixed torsion–bending mode; the labels are reported alongside. Bounded trust-region
least squares (scipy.optimize.least_squares, ``trf``) from several starts on the coarse mesh,
the best polished on the fit mesh, then the optimum re-solved one level finer (the mesh error;
the fine fit one level coarser, :data:`COMPARISON`).
Sensitivity: how far each parameter alone can move (both ways) before the frequency RMS rises by
one percentage point, from the Gauss–Newton model of the residuals at the optimum, each end then
evaluated.

Reduced objective: K and M are fixed on a mesh, so the objective is evaluated by Rayleigh–Ritz
(:mod:`fem.reduced`) on a basis built once per mesh and grown by each full solve: the rigid
motions, N_SPRINGS_FREE springs-free modes, and at every checked patch its modes and their static
responses to a step of each parameter. Each least-squares run starts from a full solve and is
checked by one where it stops (:meth:`ReducedEvaluator.check`); it is resumed from there on the
enriched basis until every residual component agrees with the full solve's to RESIDUAL_TOL. The
reduced frequencies are upper bounds of the full solve's (Courant–Fischer), exact at the checked
patches. The starts' end points, the optimum on each mesh and the comparison mesh are full solves;
the sensitivity is evaluated on the reduced model of the fit mesh (its ends within RESIDUAL_TOL of
the full solve's: this module's tests on the coarse mesh, and 4e-7 at the fit's own ends there).
``fit(..., reduced=False)`` runs every evaluation as a full solve (the baseline of
bench/attachment_fit.py).
"""

import dataclasses
import functools
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from fem.attachment import BaseRegion, ElasticPatch, SidePatch, patch_breaks, region_extent
from fem.body import HollowCylinder
from fem.model import assemble_model, build_mesh, build_model
from fem.modes import ModeSeed, cantilever_modes
from fem.reduced import RitzBasis, spring_step_responses, springs_free_modes
from fem.solver import fill_ordering
from modal_data.mode_types import MODE_TYPE_GROUPS, type_fractions

# Figure 12's mode types by the thesis's text (II.C.1.c) as MODE_TYPE_GROUPS names; None:
# "combinations of these effects", any type.
FIGURE12_TYPES = (("bending_t1", "bending_t2"), ("bending_t1", "bending_t2"), ("torsion",), None, None)
N_TARGET = len(FIGURE12_TYPES)
TYPE_WEIGHT = 0.1  # a mode wholly of another type costs as much as a 10 % frequency miss
N_SOLVED = N_TARGET  # modes solved per evaluation (cantilever_modes solves a cut pair whole)
PARAMS = ("z_centre_m", "z_length_m", "angular_width_deg", "log10_stiffness")
MODEL = "solid"
# The mesh each fit level's optimum is re-solved on for its mesh error: the next finer level, and
# for fine the next coarser (a re-solve on the 90 240-DOF 64×4×24 mesh takes minutes on SuperLU;
# bench/refinement_study.py: fine → 64×4×24 moves the base clamp's modes < 0.07 %, default → fine
# < 0.19 %, so the fine fit's mesh error is overstated, not understated).
COMPARISON = {"coarse": "default", "default": "fine", "fine": "default"}
RMS_STEP = 0.01  # sensitivity: +1 percentage point of RMS
# The reduced objective (fem.reduced) is checked by a full solve where each least-squares run
# stops, and resumed on the enriched basis until every residual component agrees with the full
# solve's to RESIDUAL_TOL: the frequencies to 1e-4 of Figure 12's (0.01 %, against a mesh error
# of 0.1–0.3 %), the type shares to RESIDUAL_TOL / TYPE_WEIGHT = 1e-3.
RESIDUAL_TOL = 1e-4
MAX_ROUNDS = 8
STEP = 1e-3  # the parameter steps of a check's static responses, as a fraction of each bound range
N_SPRINGS_FREE = 20  # springs-free elastic modes in each basis (32–95 Hz on the coarse transmitter)
# The full solves that only fill tables once x is found (the comparison mesh, the clamped
# rectangle, the base clamp, the ten modes at the optimum) stop block Lanczos at this factor
# times the modal sets' tolerance (fem.solver.lowest_modes): 3–4 block solves fewer of 10–14,
# frequencies within 4e-12, type shares 2e-13 and M_AE 2e-8 of the tight solve's on the default
# mesh, SuperLU and PARDISO alike (docs/MEASUREMENTS.md). The objective's solves keep the tight
# tolerance: their modes enter the reduced basis, and the least-squares path follows its round-off.
TABLE_TOL_FACTOR = 1e5


def bounds(body: HollowCylinder) -> tuple:
    """(lower, upper) of (z_c m, ℓ m, w deg, log10 k): the patch centre on the tube, 0.1 m to the
    tube's length, 10°–360°, k from 1e6 N/m³ (the wall, E/t ≈ 2.5e8 N/m³, is then 250× stiffer)
    to 1e12 N/m³ (within 0.05 % of a clamp on the 1 m × 90° patch)."""
    return (np.array([0.0, 0.1, 10.0, 6.0]), np.array([body.length, body.length, 360.0, 12.0]))


def patch_of(x) -> ElasticPatch:
    """The elastic patch of parameter vector x = (z_c m, ℓ m, w deg, log10 k)."""
    return ElasticPatch(SidePatch(float(x[0]), float(x[1]), float(x[2])), float(10.0 ** x[3]))


def type_share(scores: np.ndarray) -> np.ndarray:
    """Per target mode k ≤ 3 with a named type: the fraction of mode k's group scores
    (:func:`modal_data.mode_types.type_fractions`) in the named groups (0 for a mode coupled to nothing)."""
    names = list(MODE_TYPE_GROUPS)
    out = []
    for k, groups in enumerate(FIGURE12_TYPES):
        if groups is not None:
            total = scores[k].sum()
            out.append(sum(scores[k, names.index(g)] for g in groups) / total if total > 0 else 0.0)
    return np.array(out)


class _Residuals:
    """The objective's residual vectors from ``modes(x)`` (frequencies Hz, types, type shares)."""

    def frequency_residuals(self, x) -> np.ndarray:
        """f_ours,k/f_target,k − 1, k = 1..5 in order."""
        return self.modes(x)[0] / self.target - 1.0

    def residuals(self, x) -> np.ndarray:
        """The objective's residual vector: frequency residuals, then the type terms."""
        return np.r_[self.frequency_residuals(x), self.type_weight * (1.0 - self.modes(x)[2])]


def _key(x) -> tuple:
    return tuple(np.round(x, 12))


def _summary(res) -> tuple:
    """(frequencies Hz, mode types, type shares) of the first N_TARGET modes of a
    :class:`fem.modes.CantileverModes` or :class:`fem.reduced.RitzModes`."""
    return res.frequencies_hz[:N_TARGET], res.mode_types[:N_TARGET], type_share(type_fractions(res.M_AE, res.M_AR)[1])


@dataclass
class Evaluator(_Residuals):
    """Modes of the patch on one assembled model by a full eigen solve (K, M assembled once; the
    fill ordering of K + K_s computed once, as every patch has K's pattern), counting evaluations
    and time; ``tol_factor``: the eigen solves' (:func:`fem.modes.cantilever_modes`). ``start``:
    block Lanczos's start of the next solve, a :class:`fem.modes.ModeSeed` of another mesh (e.g.
    the coarser level's last modes), then each solve's own modes (DOF × mode: the next patch
    solved is near the last): fewer block steps to the same stop test."""

    model: object
    target: np.ndarray
    label: str
    n_evaluations: int = 0
    seconds: float = 0.0
    type_weight: float = TYPE_WEIGHT
    ordering: object = None
    tol_factor: float = 1.0
    cache: dict = field(default_factory=dict)
    kept: tuple = (None, None)  # (patch key, Factor of K_II) of the last solve that kept its factor
    start: object = None

    def fill_order(self):
        """The fill ordering of K's pattern, computed once: every patch's K + K_s has it (a
        spring couples the node pairs of one wall face), so do K + σ M (the springs-free solve)
        and, restricted to its interior, a clamped region's K_II."""
        if self.ordering is None:
            self.ordering = fill_ordering(self.model.K, "auto", self.model.dofs_per_node)
        return self.ordering

    def solve(self, x, keep_factor: bool = False):
        """The full solve of patch x (:func:`fem.modes.cantilever_modes`, N_SOLVED modes, from
        ``start``), cached as :meth:`modes` returns it; ``keep_factor``: the result holds its
        factor of K_II, also kept here for :meth:`factor_at` until the next such solve."""
        t0 = time.perf_counter()
        start = self.start.on(self.model.mesh) if isinstance(self.start, ModeSeed) else self.start
        res = cantilever_modes(self.model, patch_of(x), N_SOLVED, ordering=self.fill_order(), keep_factor=keep_factor,
                               tol_factor=self.tol_factor, start=start)
        self.start = res.phi_E
        self.cache[_key(x)] = _summary(res)
        if keep_factor:
            self.kept = (_key(x), res.factor)
        self.n_evaluations += 1
        self.seconds += time.perf_counter() - t0
        return res

    def modes(self, x):
        """(frequencies Hz, mode types, type shares) of the first N_SOLVED modes for patch x."""
        key = _key(x)
        if key not in self.cache:
            self.solve(x)
        return self.cache[key]

    def seed(self) -> ModeSeed | None:
        """The last solve's modes as a ModeSeed of this mesh (an elastic patch clamps no DOF: its
        modes are whole node fields), or None before any solve."""
        if self.start is None or isinstance(self.start, ModeSeed):
            return None
        return ModeSeed(self.model.mesh, self.start.T.reshape(-1, self.model.mesh.n_nodes, self.model.dofs_per_node))

    def factor_at(self, x):
        """The kept factor of K_II at patch x (see :meth:`solve`), or None."""
        key, factor = self.kept
        return factor if key == _key(x) else None

    def __getstate__(self):  # a Factor holds the solver's handles: a pickled copy (another process) has none
        return {**self.__dict__, "kept": (None, None)}


@dataclass
class ReducedEvaluator(_Residuals):
    """The same objective by Rayleigh–Ritz (:mod:`fem.reduced`) on a basis of ``full``'s mesh:
    the rigid motions, N_SPRINGS_FREE springs-free modes and the modes of every full solve
    :meth:`check` made. ``checks``: per check, the patch and the largest difference of the
    residual vectors, reduced − full, before the basis gained that solve's modes."""

    full: Evaluator
    basis: RitzBasis
    n_evaluations: int = 0
    seconds: float = 0.0
    checks: list = field(default_factory=list)
    cache: dict = field(default_factory=dict)
    checked: set = field(default_factory=set)

    @classmethod
    def on(cls, full: Evaluator) -> "ReducedEvaluator":
        """The reduced objective on ``full``'s model (one springs-free solve)."""
        free = springs_free_modes(full.model, N_SPRINGS_FREE, ordering=full.fill_order())
        return cls(full, RitzBasis.build(full.model, [free], full_solves=1))

    @property
    def target(self):
        return self.full.target

    @property
    def label(self):
        return self.full.label

    @property
    def type_weight(self):
        return self.full.type_weight

    def modes(self, x):
        """(frequencies Hz, mode types, type shares) of the first N_SOLVED Ritz pairs for patch x."""
        key = _key(x)
        if key not in self.cache:
            t0 = time.perf_counter()
            self.cache[key] = _summary(self.basis.modes(patch_of(x), N_SOLVED))
            self.n_evaluations += 1
            self.seconds += time.perf_counter() - t0
        return self.cache[key]

    def check(self, x) -> float:
        """Solve patch x in full: the largest |reduced − full| residual component there (0 if
        it was checked before: the basis holds it); the basis then gains that solve's modes and
        their static responses to a step of each parameter (:func:`fem.reduced.spring_step_responses`,
        steps of STEP × the bound range, within the bounds)."""
        if _key(x) in self.checked:
            return 0.0
        self.checked.add(_key(x))
        reduced = self.residuals(x)
        res = self.full.solve(x, keep_factor=True)
        error = float(np.max(np.abs(reduced - self.full.residuals(x))))
        t0 = time.perf_counter()
        lo, hi = bounds(self.full.model.body)
        steps = []
        for i, h in enumerate(STEP * (hi - lo)):
            a, b = x.copy(), x.copy()
            a[i], b[i] = max(x[i] - h, lo[i]), min(x[i] + h, hi[i])
            steps.append((patch_of(a), patch_of(b)))
        self.basis = self.basis.enriched(np.hstack([res.phi_E, spring_step_responses(res, steps)]))
        self.cache.clear()
        self.seconds += time.perf_counter() - t0
        self.checks.append({"mesh": self.label, **dict(zip(PARAMS, x)), "max_residual_error": error,
                            "basis_size": self.basis.size})
        return error

    def error_at(self, x) -> float:
        """The check's max |reduced − full| residual component at patch x (NaN if not checked)."""
        return next((c["max_residual_error"] for c in reversed(self.checks)
                     if _key([c[p] for p in PARAMS]) == _key(x)), np.nan)


def rms(r) -> float:
    return float(np.sqrt(np.mean(np.square(r))))


def _least_squares(ev, x0, lo, hi, free, max_nfev: int):
    """Bounded least squares over the ``free`` parameters (the others held at x0)."""
    x0 = np.asarray(x0, dtype=float)

    def full(y):
        x = x0.copy()
        x[free] = y
        return x

    r = least_squares(lambda y: ev.residuals(full(y)), x0[free], bounds=(lo[free], hi[free]), method="trf",
                      x_scale=hi[free] - lo[free], diff_step=1e-3, max_nfev=max_nfev, xtol=1e-3, ftol=1e-4)
    return full(r.x), r


def _solve(ev, x0, lo, hi, free, max_nfev: int):
    """(end point, residual evaluations besides the Jacobians' (nfev), Jacobian evaluations):
    bounded least squares from x0; on a ReducedEvaluator, checked by a full solve where it
    stops and resumed from there on the enriched basis until the check agrees to RESIDUAL_TOL
    (at most MAX_ROUNDS runs, ``max_nfev`` in all; x0 is solved in full first)."""
    if isinstance(ev, ReducedEvaluator):
        ev.check(x0)
    x, r = _least_squares(ev, x0, lo, hi, free, max_nfev)
    nfev, njev = r.nfev, r.njev
    if isinstance(ev, ReducedEvaluator):
        for _ in range(MAX_ROUNDS - 1):
            if ev.check(x) <= RESIDUAL_TOL or nfev >= max_nfev:
                break
            x, r = _least_squares(ev, x, lo, hi, free, max_nfev - nfev)
            nfev, njev = nfev + r.nfev, njev + r.njev
        ev.check(x)
    return x, nfev, njev


def full_solver(ev) -> Evaluator:
    """The full-solve Evaluator behind ``ev`` (``ev`` itself, or a ReducedEvaluator's ``full``)."""
    return ev.full if isinstance(ev, ReducedEvaluator) else ev


def fit_starts(ev, starts, lo, hi, free, max_nfev: int) -> pd.DataFrame:
    """One bounded least-squares solve per start on ``ev``'s mesh (an Evaluator or a
    ReducedEvaluator): a row per start with the start, the end point, the objective (½‖r‖²) and
    the frequency RMS (%) of the full solve there, the objective evaluations it took and the
    full solves among them (all of them on an Evaluator)."""
    rows, full = [], full_solver(ev)
    for s in starts:
        solves = full.n_evaluations
        x, nfev, njev = _solve(ev, s, lo, hi, free, max_nfev)
        rows.append({**{f"start_{p}": v for p, v in zip(PARAMS, s)}, **dict(zip(PARAMS, x)),
                     "objective": 0.5 * float(np.sum(full.residuals(x) ** 2)),
                     "rms_pct": 100.0 * rms(full.frequency_residuals(x)),
                     "evaluations": int(nfev + free.sum() * njev), "full_solves": full.n_evaluations - solves})
    return pd.DataFrame(rows)


DEFAULT_STARTS = ((2.0, 1.0, 90.0, 9.0), (0.5, 1.0, 180.0, 8.0), (1.0, 2.0, 90.0, 10.0))


def fit(body: HollowCylinder, target_hz, level: str = "default", starts=DEFAULT_STARTS,
        log10_stiffness: float | None = None, max_nfev: int = 25, polish_nfev: int = 3,
        progress=lambda items, desc: items, reduced: bool = True) -> "AttachmentFit":
    """Fit the elastic patch to the first five ``target_hz`` (Hz) on the ``level`` solid.

    Each of ``starts`` ((z_c m, ℓ m, w deg, log10 k) vectors) is solved on the coarse mesh (at
    most ``max_nfev`` residual evaluations besides the Jacobians), the best (least objective;
    its mirror image z_c → L − z_c if that is nearer A, which the symmetric tube cannot tell
    apart) polished on ``level`` (``polish_nfev``) and re-solved on its COMPARISON mesh.
    ``reduced``: evaluate the objective on the reduced model (see the module's docstring), else
    by a full solve each.
    ``log10_stiffness``: hold k at 10**value N/m³ instead of fitting it (e.g. 12, a clamp).
    Returns an :class:`AttachmentFit`: :func:`fit_on_level`, then its :func:`comparison_jobs`
    (which a caller may run elsewhere, beside each other)."""
    on_level = fit_on_level(body, target_hz, level, starts, log10_stiffness, max_nfev, polish_nfev, progress, reduced)
    return with_comparison(on_level, *(job() for job in comparison_jobs(on_level, target_hz)))


def fit_on_level(body: HollowCylinder, target_hz, level: str = "default", starts=DEFAULT_STARTS,
                 log10_stiffness: float | None = None, max_nfev: int = 25, polish_nfev: int = 3,
                 progress=lambda items, desc: items, reduced: bool = True) -> "AttachmentFit":
    """:func:`fit` (same parameters) but for the solves of :func:`comparison_jobs` (the optimum on
    the COMPARISON mesh, the clamped rectangle): an AttachmentFit of the fit level alone
    (``levels`` = (level,), no ``rigid`` and ``extent``); :func:`with_comparison` adds those."""
    target = np.asarray(target_hz, dtype=float)[:N_TARGET]
    lo, hi = bounds(body)
    free = np.ones(len(PARAMS), bool)
    starts = [np.array(s, dtype=float) for s in starts]
    if log10_stiffness is not None:
        free[3] = False
        for s in starts:
            s[3] = log10_stiffness
    t0 = time.perf_counter()
    objective = ReducedEvaluator.on if reduced else (lambda full: full)
    coarse = objective(Evaluator(build_model(body, MODEL, "coarse"), target, "coarse"))
    start_df = fit_starts(coarse, progress(starts, "attachment fit"), lo, hi, free, max_nfev)
    x = start_df.loc[start_df["objective"].idxmin(), list(PARAMS)].to_numpy(dtype=float)
    if x[0] > 0.5 * body.length:  # the tube and its mesh are symmetric in z: the mirror image, nearer A
        x[0] = body.length - x[0]
    evs = {"coarse": coarse}
    if level != "coarse":
        evs[level] = objective(Evaluator(build_model(body, MODEL, level), target, level,
                                         start=full_solver(coarse).seed()))
        x = _solve(evs[level], x, lo, hi, free, polish_nfev)[0]
    if isinstance(evs[level], ReducedEvaluator):
        evs[level].check(x)  # a no-op where a run stopped; a mirrored coarse optimum is solved here
    fit_ev = full_solver(evs[level])
    sens = sensitivity(evs[level], x, lo, hi, free)
    base = cantilever_modes(fit_ev.model, BaseRegion(), N_SOLVED, ordering=fit_ev.fill_order(),
                            tol_factor=TABLE_TOL_FACTOR)
    all_ten = cantilever_modes(fit_ev.model, patch_of(x), len(target_hz), ordering=fit_ev.ordering,
                               factor=fit_ev.factor_at(x), tol_factor=TABLE_TOL_FACTOR)
    reduced_evs = {k: ev for k, ev in evs.items() if isinstance(ev, ReducedEvaluator)}
    return AttachmentFit(
        x=x, starts=start_df, modes=mode_table(level, target, *fit_ev.modes(x)), sensitivity=sens, levels=(level,),
        rigid=None, extent=None, base=mode_table(level, target, *_summary(base)),
        prediction=pd.DataFrame({"mesh": level, "mode": np.arange(1, len(target_hz) + 1),
                                 "figure12_hz": np.asarray(target_hz, float), "our_hz": all_ten.frequencies_hz,
                                 "our_type": all_ten.mode_types,
                                 "residual_pct": 100.0 * (all_ten.frequencies_hz / np.asarray(target_hz) - 1)}),
        body=body, seconds=time.perf_counter() - t0,
        full_solves={k: (full_solver(ev).n_evaluations, full_solver(ev).seconds) for k, ev in evs.items()},
        reduced_work={k: (ev.n_evaluations, ev.seconds, ev.basis.size, ev.basis.full_solves)
                      for k, ev in reduced_evs.items()},
        reduced_error=reduced_evs[level].error_at(x) if level in reduced_evs else None,
        evaluators={k: full_solver(ev) for k, ev in evs.items()}, reduced=reduced_evs, seed=ModeSeed.of(all_ten))


@dataclass(frozen=True)
class ComparisonSolves:
    """One of :func:`comparison_jobs`' results: the AttachmentFit tables it adds rows to
    (``modes``, or ``rigid`` and ``extent``; None: not this one's), its full solves
    (``full_solves``: count, s; None: none counted), its wall time (s) and the live Evaluator
    (transient)."""

    modes: pd.DataFrame | None = None
    rigid: pd.DataFrame | None = None
    extent: pd.DataFrame | None = None
    full_solves: tuple | None = None
    seconds: float = 0.0
    evaluator: object = field(default=None, metadata={"transient": True})


def comparison_patch(body: HollowCylinder, x, target_hz, level: str, seed: ModeSeed | None = None) -> ComparisonSolves:
    """The elastic patch x re-solved on COMPARISON[level]: the mesh error of the fitted frequencies;
    ``seed``: the modes at x on ``level``, which start the eigen solve."""
    t0 = time.perf_counter()
    target = np.asarray(target_hz, dtype=float)[:N_TARGET]
    other = COMPARISON[level]
    compared = Evaluator(build_model(body, MODEL, other), target, other, tol_factor=TABLE_TOL_FACTOR, start=seed)
    return ComparisonSolves(modes=mode_table(other, target, *compared.modes(x)),
                            full_solves=(compared.n_evaluations, compared.seconds), seconds=time.perf_counter() - t0,
                            evaluator=compared)


def comparison_rigid(body: HollowCylinder, x, target_hz, level: str, ordering=None) -> ComparisonSolves:
    """The clamped rectangle of x on ``level`` and COMPARISON[level] (:func:`rigid_patch`);
    ``ordering``: the fill ordering of ``level``'s K (:meth:`Evaluator.fill_order`), reused there."""
    t0 = time.perf_counter()
    rigid, extent = rigid_patch(body, x, (level, COMPARISON[level]), np.asarray(target_hz, dtype=float)[:N_TARGET],
                                {level: ordering})
    return ComparisonSolves(rigid=rigid, extent=extent, seconds=time.perf_counter() - t0)


def comparison_jobs(fit: "AttachmentFit", target_hz) -> tuple:
    """The solves that complete :func:`fit_on_level`'s ``fit`` (with its live ``evaluators``
    and ``seed``) once x is known, as picklable callables of no argument returning
    :class:`ComparisonSolves`, for :func:`with_comparison`: each needs only x and a few arrays of
    the fit (its mesh's fill ordering, its modes at x to start the COMPARISON mesh's eigen solve),
    so they may run beside each other (brm.pipeline hands them to its workers)."""
    level = fit.levels[0]
    return (functools.partial(comparison_patch, fit.body, fit.x, target_hz, level, fit.seed),
            functools.partial(comparison_rigid, fit.body, fit.x, target_hz, level, fit.evaluators[level].ordering))


def with_comparison(fit: "AttachmentFit", *parts: ComparisonSolves) -> "AttachmentFit":
    """``fit`` (:func:`fit_on_level`'s, on its level alone) with the rows of the results
    ``parts`` of its :func:`comparison_jobs` added: the AttachmentFit :func:`fit` returns."""
    level = fit.levels[0]
    other = COMPARISON[level]
    tables = {name: pd.concat([t for t in (getattr(fit, name), *(getattr(p, name) for p in parts)) if t is not None],
                              ignore_index=True) for name in ("modes", "rigid", "extent")}
    live = {other: p.evaluator for p in parts if p.evaluator is not None}
    return dataclasses.replace(
        fit, levels=(level, other), **tables, seconds=fit.seconds + sum(p.seconds for p in parts),
        full_solves={**fit.full_solves, **{other: p.full_solves for p in parts if p.full_solves is not None}},
        evaluators={**fit.evaluators, **live} if live else {})


@dataclass(frozen=True)
class AttachmentFit:
    """The fitted elastic side patch (:func:`fit`).

    x : the optimum (z_c m, ℓ m, w deg, log10 k with k in N/m³).
    starts : one row per start (its end point, objective, RMS, full solves).
    modes : per-mode table of the optimum on the fit mesh and its COMPARISON mesh.
    sensitivity : the objective at each parameter's ends of its range around x.
    levels : (fit mesh, COMPARISON mesh) labels ((fit mesh,) alone from :func:`fit_on_level`).
    rigid, extent : the clamped (RBE2) patch of the same rectangle on both meshes, and its
        selected nodes' extent and element size (None from :func:`fit_on_level`).
    base : the base clamp on the fit mesh, per mode.
    prediction : all of the target's modes at the optimum on the fit mesh (beyond the fifth: not fitted).
    body : the fitted HollowCylinder; seconds : the fit's solve time in all (s; its COMPARISON
        mesh's solves may have run beside the rest).
    full_solves : {mesh label: (full solves, s)}; reduced_work : {mesh label: (reduced evaluations,
        s, basis vectors, full solves behind the basis)} (empty on the full path).
    reduced_error : the reduced model's largest residual error at x on the fit mesh (None: full path).
    evaluators, reduced : the live solver objects of this run (Evaluator / ReducedEvaluator by mesh
        label), for callers that evaluate further; not results, so absent (empty) from a fit
        reused from the study cache.
    seed : the ten modes at x on the fit mesh (their leading block), which start the COMPARISON
        mesh's solve (:func:`comparison_jobs`); transient too."""

    x: np.ndarray
    starts: pd.DataFrame
    modes: pd.DataFrame
    sensitivity: pd.DataFrame
    levels: tuple
    rigid: pd.DataFrame
    extent: pd.DataFrame
    base: pd.DataFrame
    prediction: pd.DataFrame
    body: HollowCylinder
    seconds: float
    full_solves: dict
    reduced_work: dict
    reduced_error: float | None
    evaluators: dict = field(default_factory=dict, metadata={"transient": True})
    reduced: dict = field(default_factory=dict, metadata={"transient": True})
    seed: ModeSeed | None = field(default=None, metadata={"transient": True})


def _type_label(groups) -> str:
    return "combination" if groups is None else " or ".join(groups)


def mode_table(label: str, target, freqs, types, shares) -> pd.DataFrame:
    """One row per target mode on mesh ``label``: Figure 12's value and implied type, ours
    (Hz, type label, share of the implied type) and the residual (%)."""
    r = np.asarray(freqs) / target - 1.0
    share = np.full(N_TARGET, np.nan)
    share[[k for k, g in enumerate(FIGURE12_TYPES) if g is not None]] = shares
    return pd.DataFrame({"mesh": label, "mode": np.arange(1, N_TARGET + 1), "figure12_hz": target,
                         "figure12_type": [_type_label(g) for g in FIGURE12_TYPES], "our_hz": freqs,
                         "our_type": types, "type_share": share, "residual_pct": 100.0 * r,
                         "rms_pct": 100.0 * rms(r)})


def sensitivity(ev: Evaluator, x, lo, hi, free) -> pd.DataFrame:
    """Per parameter: the step down and up (others fixed) that raises the frequency RMS by
    RMS_STEP in the Gauss–Newton model r(x + δ eᵢ) ≈ r + Jᵢ δ (J by central differences),
    clipped to the bounds, and the RMS actually computed there (on ``ev``'s mesh)."""
    r0 = ev.frequency_residuals(x)
    rms0 = rms(r0)
    rows = []
    for i in np.flatnonzero(free):
        name = PARAMS[i]
        h = 1e-3 * (hi[i] - lo[i])
        xp, xm = x.copy(), x.copy()
        xp[i], xm[i] = min(x[i] + h, hi[i]), max(x[i] - h, lo[i])
        j = (ev.frequency_residuals(xp) - ev.frequency_residuals(xm)) / (xp[i] - xm[i])
        a, b, c = np.mean(j * j), 2.0 * np.mean(r0 * j), rms0**2 - (rms0 + RMS_STEP) ** 2
        disc = np.sqrt(b * b - 4.0 * a * c)  # c < 0: two real roots, one each way
        row = {"parameter": name, "value": x[i], "mesh": ev.label}
        for side, d in zip(("down", "up"), ((-b - disc) / (2 * a), (-b + disc) / (2 * a))):
            xe = x.copy()
            xe[i] = np.clip(x[i] + d, lo[i], hi[i])
            row[f"{side}_to"] = xe[i]
            row[f"{side}_at_bound"] = bool(xe[i] != x[i] + d)
            row[f"rms_at_{side}_pct"] = 100.0 * rms(ev.frequency_residuals(xe))
        rows.append(row)
    return pd.DataFrame(rows)


def element_edges(mesh) -> dict:
    """Largest axial (m) and angular (deg) element edge of a hex20 tube mesh."""
    p, c = mesh.points, mesh.cells
    dz = np.abs(p[c[:, 4], 2] - p[c[:, 0], 2])  # local nodes 0 → 4: ζ (z)
    th = np.degrees(np.arctan2(p[:, 1], p[:, 0]))
    dth = (th[c[:, 3]] - th[c[:, 0]]) % 360.0  # local nodes 0 → 3: η (θ)
    return {"max_axial_edge_m": float(dz.max()), "max_angular_edge_deg": float(dth.max())}


def rigid_patch(body, x, levels, target, orderings=None) -> tuple:
    """The clamped (RBE2) patch of the fitted rectangle on each mesh level of ``levels``, each
    mesh built with rings and meridians on the patch's edges: (per-mode table, the extent of the
    selected nodes and the element size per mesh). ``orderings``: {level: fill ordering of K of
    the same level without the breaks}, reused where the breaks moved edges without changing the
    connectivity (:func:`fem.mesh.base.edge_positions` keeps the counts). Each level's modes
    start the next level's eigen solve (:class:`fem.modes.ModeSeed`)."""
    patch = patch_of(x).patch
    tables, extents, seed = [], [], None
    for level in levels:
        mesh = build_mesh(body, MODEL, level, **patch_breaks(patch))
        ordering = (orderings or {}).get(level)
        same = ordering is not None and np.array_equal(build_mesh(body, MODEL, level).cells, mesh.cells)
        res = cantilever_modes(assemble_model(body, mesh, MODEL, level), patch, N_SOLVED,
                               ordering=ordering if same else None, tol_factor=TABLE_TOL_FACTOR,
                               start=None if seed is None else seed.on(mesh))
        seed = ModeSeed.of(res)
        tables.append(mode_table(level, target, *_summary(res)))
        extents.append({"mesh": level, **region_extent(mesh, res.part.region_nodes, patch.azimuth_deg),
                        **element_edges(mesh)})
    return pd.concat(tables, ignore_index=True), pd.DataFrame(extents)
