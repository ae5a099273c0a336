"""The unit systems a Craig–Bampton file may be written in or read from, and the conversion.

NASTRAN has no unit field: a model is in whatever consistent set its author chose, the common
ones being SI, mm–t–s and in–lbf·s²/in–s. Each :class:`UnitSystem` states its length and mass
units in SI (time is the second in all three, angles the radian):

=============  ===================================  ===========  =====================
name           mass, length, time                   force        1 unit of mass
=============  ===================================  ===========  =====================
``SI``         kg, m, s                             N            1 kg
``mm-t-s``     t (tonne), mm, s                     N            1000 kg
``in-lbf-s``   lbf·s²/in (slinch), in, s            lbf          4.4482216152605 / 0.0254 kg
=============  ===================================  ===========  =====================

(1 in = 0.0254 m and 1 lbf = 4.4482216152605 N exactly, by the 1959 international yard and
pound.) Conversion of a Craig–Bampton matrix (mass, stiffness or damping) with DOF kinds from
its table (components 1–3 translations, 4–6 rotations, 0 modal coordinates): an entry couples
coordinates i and j with the dimension energy / (x_i x_j), so with s_i the SI size of one unit
of coordinate i — L for a translation, 1 for a rotation, √M·L for a modal coordinate of unit
modal mass (its kinetic energy is ½ q̇²) — and E = M·L² the SI size of one unit of energy,

    A_new[i, j] = A_SI[i, j] · s_i · s_j / E .

So the modal mass stays I, the modal stiffness ω² and damping 2ζω (1/s) stay as they are, the
rigid mass goes to mass units, M_AE to √mass (·length for rotations). This is the transform of
pyyeti's ``cb.cbconvert`` (its D·M·C), which the tests use as the independent check.
"""

from dataclasses import dataclass

import numpy as np

from brm_kernel.errors import ModalDataError

LBF_N = 4.4482216152605
INCH_M = 0.0254


@dataclass(frozen=True)
class UnitSystem:
    """A consistent unit system: ``length_m`` metres and ``mass_kg`` kilograms per unit (time: s)."""

    name: str
    length_m: float
    mass_kg: float
    description: str

    @property
    def text(self) -> str:
        """The units text written into files (``$ UNITS:``, ``.mat`` ``units``); its first word is the name."""
        return f"{self.name}: {self.description}; frequencies rad/s"


UNIT_SYSTEMS = {u.name: u for u in (
    UnitSystem("SI", 1.0, 1.0, "kg, m, s, rad (forces N, moments N*m)"),
    UnitSystem("mm-t-s", 1e-3, 1e3, "t (1000 kg), mm, s, rad (forces N, moments N*mm)"),
    UnitSystem("in-lbf-s", INCH_M, LBF_N / INCH_M, "lbf*s^2/in (slinch), in, s, rad (forces lbf, moments lbf*in)"),
)}
SI = UNIT_SYSTEMS["SI"]


def unit_system(text, key: str = "units", file=None) -> UnitSystem:
    """The :class:`UnitSystem` named by the first word of ``text`` (``"SI"``, ``"mm-t-s: …"``;
    case-insensitive, a trailing ``:`` or ``,`` ignored); anything else raises
    :class:`ModalDataError` naming ``key``, the name given and the allowed names."""
    words = str(text or "").strip().split()
    name = words[0].rstrip(":,;") if words else ""
    for system in UNIT_SYSTEMS.values():
        if name.upper() == system.name.upper():
            return system
    raise ModalDataError(key, f"unit system {name or str(text)!r} is not known; allowed: {', '.join(UNIT_SYSTEMS)} "
                              "(mass, length, time: kg m s, t mm s, lbf*s^2/in in s)", file=file)


def coordinate_sizes(table, system: UnitSystem) -> np.ndarray:
    """SI size of one ``system`` unit of each DOF of ``table`` ((N, 2) id, component): L for
    components 1–3, 1 for 4–6, √M·L for scalar points (component 0, unit-modal-mass coordinates)."""
    comps = np.asarray(table)[:, 1]
    return np.where(comps == 0, np.sqrt(system.mass_kg) * system.length_m,
                    np.where(comps <= 3, system.length_m, 1.0))


def convert_matrix(a, table, source: UnitSystem, target: UnitSystem) -> np.ndarray:
    """Craig–Bampton mass, stiffness or damping ``a`` (DOF ``table``) from ``source`` to
    ``target`` units (module doc)."""
    s = coordinate_sizes(table, target) / coordinate_sizes(table, source)
    energy = (source.mass_kg * source.length_m**2) / (target.mass_kg * target.length_m**2)
    return np.asarray(a, float) * np.outer(s, s) * energy


def convert_length(x, source: UnitSystem, target: UnitSystem) -> np.ndarray:
    """Coordinates ``x`` from ``source`` to ``target`` length units."""
    return np.asarray(x, float) * (source.length_m / target.length_m)
