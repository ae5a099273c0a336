"""Mode types from the coupling alone: one classification for the FE stage (which names its
modes) and the reader (which refuses a set whose stored types contradict its own M_AE, M_AR)."""

import numpy as np

from modal_data.mac import effective_mass_fraction

# Participation (fraction of the direction's rigid mass) below which a mode counts as not
# coupled to rigid motion (shell/ovalling modes couple exactly zero by symmetry).
UNCOUPLED_FRACTION = 1e-6
MODE_TYPE_GROUPS = {  # bending about t1 deflects along t2, and so on
    "bending_t1": (1, 3),
    "bending_t2": (0, 4),
    "axial": (2,),
    "torsion": (5,),
}
FE_MODE_TYPES = (*MODE_TYPE_GROUPS, "shell")


def classify_modes(m_ae: np.ndarray, m_ar: np.ndarray) -> tuple:
    """Mode type from the shape's coupling to rigid motion about the body's centre of mass
    (not A, so that a side attachment does not mix rotations into translations): the
    direction group (bending about t1 = ty + rx, about t2 = tx + ry, axial = tz, torsion = rz)
    with the largest effective-mass fraction; ``shell`` (ovalling/breathing) when it couples to
    none. With c the CM relative to A (from M_AR's first moments), u_A = u_C + S(c) θ."""
    frac, scores = type_fractions(m_ae, m_ar)
    names = list(MODE_TYPE_GROUPS)
    return tuple("shell" if f.max() < UNCOUPLED_FRACTION else names[int(np.argmax(sc))]
                 for f, sc in zip(frac, scores))


def type_fractions(m_ae: np.ndarray, m_ar: np.ndarray):
    """(fractions (n, 6), group scores (n, len(MODE_TYPE_GROUPS))): each mode's effective-mass
    fraction per direction about the body's centre of mass (see :func:`classify_modes`) and
    their sums per direction group, in MODE_TYPE_GROUPS order."""
    m = m_ar[0, 0]
    s = m_ar[3:, :3] / m  # = S(c)
    t = np.eye(6)
    t[:3, 3:] = s
    m_ae_c, m_ar_c = m_ae @ t, t.T @ m_ar @ t
    frac = effective_mass_fraction(m_ae_c, m_ar_c)["per_mode"]
    return frac, np.stack([frac[:, list(cols)].sum(axis=1) for cols in MODE_TYPE_GROUPS.values()], axis=1)
