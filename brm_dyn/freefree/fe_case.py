"""The FE case: two FE modal sets (beam / shell / solid, ``source: fem``) + a layout →
free-free frequencies over α ∈ [0, π] with the 6 rigid DOF of {B} at B* (Eq 13–18, 24–25).

Each set supplies M_AE (n × 6, columns tx ty tz rx ry rz, about its attachment point A in its
body frame; kg^½, kg^½·m), M_AR (6 × 6 about A; kg, kg·m, kg·m²) and the cantilever ω (rad/s).
The layout's attachment_m must be the set's coupling point; B* must be at the layout origin.
"""

import numpy as np

from brm_dyn.errors import FreeFreeInputError, check
from brm_dyn.freefree.eigen import FreeFreeResult, assemble_free_free, default_alpha_grid, free_free_eigen
from brm_dyn.spacecraft.inertia import rigid_body_from_mass_matrix
from brm_dyn.spacecraft.layout import BODIES, Layout, load_layout
from brm_dyn.spacecraft.transforms import SystemMatrices, transform_to_body
from modal_data.modal_set import DOF_NAMES, ModalSet

N_RIGID = 6


def _checked_set(sets: dict, body: str, layout: Layout, n_modes: int | None) -> ModalSet:
    check(body in sets, FreeFreeInputError, "sets", sorted(sets), f"a dict with keys {BODIES}")
    s = sets[body]
    c = s.coupling
    check(c.point == "A" and c.frame == "body" and tuple(c.columns) == DOF_NAMES, FreeFreeInputError,
          f"sets[{body!r}].coupling", (c.point, c.frame, tuple(c.columns)),
          f"('A', 'body', {DOF_NAMES}) — an FE set about its attachment point")
    check(s.M_AR is not None, FreeFreeInputError, f"sets[{body!r}].M_AR", None, "a 6 × 6 array")
    a = layout.placement(body).attachment_m
    check(np.allclose(c.coordinates, a, rtol=0.0, atol=1e-9), FreeFreeInputError,
          f"{layout.source}: {body}.attachment_m", a.tolist(),
          f"the modal set's coupling point {tuple(c.coordinates)} m")
    if n_modes is not None:
        check(isinstance(n_modes, int) and 1 <= n_modes <= s.n_modes, FreeFreeInputError,
              "n_modes", n_modes, f"an integer in [1, {s.n_modes}] ({s.name})")
    return s


def fe_system(sets: dict, layout: Layout | None = None, alpha=None,
              n_modes: int | None = None):
    """Eq 15–18 and Eq 24 for the FE sets: (SystemMatrices, M, K, omega) over ``alpha``
    (default 181 angles on [0, π]); ``n_modes`` keeps the first n modes of each set."""
    layout = load_layout() if layout is None else layout
    alpha = default_alpha_grid() if alpha is None else np.atleast_1d(np.asarray(alpha, float))
    chosen = {b: _checked_set(sets, b, layout, n_modes) for b in BODIES}
    k = {b: chosen[b].n_modes if n_modes is None else n_modes for b in BODIES}
    layout.check_centre_of_mass({b: rigid_body_from_mass_matrix(chosen[b].M_AR, f"{b}.M_AR")
                                 for b in BODIES})
    system: SystemMatrices = transform_to_body(
        layout, {b: chosen[b].M_AR for b in BODIES}, {b: chosen[b].M_AE[:k[b]] for b in BODIES}, alpha)
    omega = {b: chosen[b].omega_rad_s[:k[b]] for b in BODIES}
    M, K = assemble_free_free(omega["transmitter"], omega["receiver"], system.transmitter.M_AEO,
                              system.receiver.M_AEO, system.M_ARO)
    return system, M, K, omega


def fe_free_free(sets: dict, layout: Layout | None = None, alpha=None, n_modes: int | None = None,
                 method: str = "condensed") -> FreeFreeResult:
    """Free-free roots of the spacecraft from the FE modal sets (Eq 24–25), 6 rigid DOF at B*.

    Parameters
    ----------
    sets : {"transmitter": ModalSet, "receiver": ModalSet}, FE sets about their A in the body
        frame (``source: fem``), ω already scaled if a frequency scale S applies.
    layout : :class:`brm_dyn.spacecraft.layout.Layout` (default: the packaged one).
    alpha : gimbal angles (rad) (default 181 on [0, π]).
    n_modes : keep the first n modes of each set (default all).
    method : as :func:`brm_dyn.freefree.eigen.free_free_eigen`.

    Returns
    -------
    FreeFreeResult over ``alpha`` ("free-free with a rigid interface" at each A)."""
    system, M, K, _ = fe_system(sets, layout, alpha, n_modes)
    return free_free_eigen(M, K, N_RIGID, system.alpha_rad, method=method)
