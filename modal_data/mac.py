"""Mode-shape algebra shared by the writer, the validator and the comparisons.

- :func:`mac` — the modal assurance criterion matrix.
- The mode sign rule (restated in every file, ``conventions.mode_sign_rule``): in each mode the
  component of largest magnitude is positive; components within a relative ``SIGN_TIE_RTOL``
  of the largest count as tied and the lowest flat index among them decides (flat index =
  node-major, component-minor, i.e. the global DOF order tx ty tz rx ry rz per node). Flipping
  a mode flips its row of M_AE (Eq 13: M_AE = Φ_Eᵀ M_II Φ_R + Φ_Eᵀ M_IA is linear in Φ_E), so
  apply the rule to a whole set with :func:`apply_mode_sign_rule`. The rule fixes signs only:
  the orientation of a degenerate pair (any rotation of its two shapes) is the FE stage's job.
- :func:`effective_mass_fraction` — per mode and direction, M_AE[k, j]² / M_AR[j, j], and its
  running sum over modes (Eq 13 rigid mass M_AR about the coupling point).
"""

import dataclasses

import numpy as np

from brm_kernel.errors import require
from modal_data.modal_set import DOF_NAMES, ModalSet

SIGN_TIE_RTOL = 1e-6


def _modes_first(phi, mode_axis: int) -> np.ndarray:
    """(n_modes, n_values) view of ``phi`` with the modes along ``mode_axis``."""
    phi = np.asarray(phi)
    require(phi.ndim >= 1 and -phi.ndim <= mode_axis < phi.ndim, "mode_axis", mode_axis,
            f"an axis of the {phi.ndim}-D mode array")
    moved = np.moveaxis(phi, mode_axis, 0)
    return moved.reshape(moved.shape[0], -1)


def mode_signs(phi, mode_axis: int = 0) -> np.ndarray:
    """±1 per mode that makes ``phi`` obey the mode sign rule (+1 for an all-zero mode)."""
    flat = _modes_first(phi, mode_axis)
    mag = np.abs(flat)
    peak = mag.max(axis=1, initial=0.0)
    # first index whose magnitude is tied with the peak (argmax of a boolean = first True)
    lead = np.argmax(mag >= (1.0 - SIGN_TIE_RTOL) * peak[:, None], axis=1)
    lead_value = flat[np.arange(flat.shape[0]), lead] if flat.shape[1] else np.zeros(flat.shape[0])
    return np.where(lead_value < 0.0, -1.0, 1.0)


def fix_mode_signs(phi, mode_axis: int = 0) -> np.ndarray:
    """``phi`` with each mode (index along ``mode_axis``) flipped to obey the mode sign rule.

    For ModeShapes arrays (n_modes, n_nodes, n_comp) use the default ``mode_axis=0``; for an
    interior-DOF matrix Φ_E (n_dof × n_modes) pass ``mode_axis=1``. Idempotent."""
    phi = np.asarray(phi)
    shape = [1] * phi.ndim
    shape[mode_axis] = -1
    return phi * mode_signs(phi, mode_axis).reshape(shape)


def apply_mode_sign_rule(modal_set: ModalSet) -> ModalSet:
    """The set with each mode of ``shapes.phi_E`` sign-fixed and its M_AE row flipped with it."""
    require(modal_set.shapes is not None, "modal_set.shapes", None, "ModeShapes (the rule acts on phi_E)")
    signs = mode_signs(modal_set.shapes.phi_E)
    shapes = dataclasses.replace(modal_set.shapes, phi_E=modal_set.shapes.phi_E * signs[:, None, None])
    return dataclasses.replace(modal_set, shapes=shapes, M_AE=modal_set.M_AE * signs[:, None])


def mac(a, b, weight=None) -> np.ndarray:
    """Modal assurance criterion MAC[i, j] = |aᵢᴴ W bⱼ|² / ((aᵢᴴ W aᵢ)(bⱼᴴ W bⱼ)), in [0, 1].

    ``a`` (m_a, …) and ``b`` (m_b, …): modes along the first axis, the remaining axes (e.g.
    n_nodes × n_comp) flattened and equal in size. ``weight``: W, a symmetric positive definite
    (sparse or dense) matrix on the flattened values — e.g. the mass matrix, which makes the
    MAC of M-orthonormal modes the squared cosine of the angle in the kinetic-energy metric —
    or None for W = 1. Insensitive to scaling and sign of each mode."""
    fa, fb = _modes_first(a, 0), _modes_first(b, 0)
    require(fa.shape[1] == fb.shape[1], "b.shape", np.shape(b), f"modes of {fa.shape[1]} values, as in a")
    if weight is not None:
        require(np.shape(weight) == (fa.shape[1],) * 2, "weight.shape", np.shape(weight),
                f"({fa.shape[1]}, {fa.shape[1]}) for modes of {fa.shape[1]} values")
        wa, wb = (weight @ fa.T).T, (weight @ fb.T).T
    else:
        wa, wb = fa, fb
    na = np.einsum("ij,ij->i", fa.conj(), wa).real
    nb = np.einsum("ij,ij->i", fb.conj(), wb).real
    require(bool(np.all(na > 0.0)), "a", "a zero mode", "modes with a nonzero norm")
    require(bool(np.all(nb > 0.0)), "b", "a zero mode", "modes with a nonzero norm")
    return np.abs(fa.conj() @ wb.T) ** 2 / np.outer(na, nb)


def effective_mass_fraction(M_AE, M_AR, columns=DOF_NAMES) -> dict:
    """{"per_mode": (n, c), "cumulative": (n, c)}: M_AE[k, j]² / M_AR[d_j, d_j], d_j the DOF of
    column j; cumulative is the running sum over modes (≤ 1 when Σ_k M_AE,kᵀ M_AE,k ≤ M_AR)."""
    M_AE, M_AR = np.asarray(M_AE, dtype=float), np.asarray(M_AR, dtype=float)
    require(all(c in DOF_NAMES for c in columns), "columns", tuple(columns), f"a subset of {DOF_NAMES}")
    require(M_AE.ndim == 2 and M_AE.shape[1] == len(columns), "M_AE.shape", M_AE.shape,
            f"(n_modes, {len(columns)}) for columns {tuple(columns)}")
    require(M_AR.shape == (6, 6), "M_AR.shape", M_AR.shape, "(6, 6)")
    diag = np.diag(M_AR)[[DOF_NAMES.index(c) for c in columns]]
    require(bool(np.all(diag > 0.0)), "diag(M_AR)", diag, "positive rigid masses and inertias")
    per_mode = M_AE**2 / diag
    return {"per_mode": per_mode, "cumulative": np.cumsum(per_mode, axis=0)}


# Relative frequency gap below which two modes count as one degenerate pair (the axisymmetric
# tube's pairs agree to ~1e-12; distinct modes here differ by > 1e-4).
PAIR_RTOL = 2e-6


def degenerate_groups(frequencies, rtol: float = PAIR_RTOL) -> list:
    """Index groups of numerically degenerate modes of an ascending frequency list, in order:
    consecutive modes within ``rtol`` (relative) of the group's first frequency."""
    f = np.asarray(frequencies, dtype=float)
    out, k = [], 0
    while k < f.size:
        j = k + 1
        while j < f.size and abs(f[j] - f[k]) <= rtol * f[k]:
            j += 1
        out.append(list(range(k, j)))
        k = j
    return out


def distinct_frequencies(frequencies, n: int | None = None, rtol: float = PAIR_RTOL) -> np.ndarray:
    """The first ``n`` frequencies with each degenerate group counted once."""
    f = np.asarray(frequencies, dtype=float)
    return np.array([f[g[0]] for g in degenerate_groups(f, rtol)][:n])
