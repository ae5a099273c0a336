"""Hollow-cylinder telescope bodies (thesis Figure 11) and their exact rigid mass.

Body frame (the thesis's t frame for the transmitter, ρ frame for the receiver, translated):
t3 (z) along the cylinder axis, the base face at z = 0, the axis through x = y = 0.
SI units throughout: m, Pa, kg/m³, kg.

DOF order of every 6-vector and 6 × 6 matrix: (tx, ty, tz, rx, ry, rz) (``modal_data.DOF_NAMES``),
translations in m, rotations in rad, about the axes of the body frame.
"""

from dataclasses import dataclass

import numpy as np

from fem.errors import require
from brm_kernel.rigid_body import hollow_cylinder_inertia, rigid_mass_matrix
from brm_kernel.thesis import FIGURE11


@dataclass(frozen=True)
class HollowCylinder:
    """A homogeneous isotropic hollow circular cylinder (Figure 11 parameters, SI units)."""

    name: str
    inner_diameter: float  # m
    outer_diameter: float  # m
    length: float  # m
    youngs_modulus: float  # Pa
    poisson_ratio: float  # -
    density: float  # kg/m³

    def __post_init__(self):
        for field in ("inner_diameter", "outer_diameter", "length", "youngs_modulus", "poisson_ratio", "density"):
            v = getattr(self, field)
            require(isinstance(v, (int, float)) and np.isfinite(v), field, v, "a finite number")
        require(self.inner_diameter >= 0.0, "inner_diameter", self.inner_diameter, "0 <= inner_diameter < outer_diameter (m)")
        require(self.outer_diameter > self.inner_diameter, "outer_diameter", self.outer_diameter,
                f"outer_diameter > inner_diameter = {self.inner_diameter} m")
        require(self.length > 0.0, "length", self.length, "length > 0 m")
        require(self.youngs_modulus > 0.0, "youngs_modulus", self.youngs_modulus, "youngs_modulus > 0 Pa")
        require(-1.0 < self.poisson_ratio < 0.5, "poisson_ratio", self.poisson_ratio, "-1 < poisson_ratio < 0.5")
        require(self.density > 0.0, "density", self.density, "density > 0 kg/m³")

    # --- section and material (exact, used by the beam and by checks) ---
    @property
    def ri(self) -> float:
        return 0.5 * self.inner_diameter

    @property
    def ro(self) -> float:
        return 0.5 * self.outer_diameter

    @property
    def mid_radius(self) -> float:
        return 0.5 * (self.ri + self.ro)

    @property
    def thickness(self) -> float:
        return self.ro - self.ri

    @property
    def shear_modulus(self) -> float:
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def area(self) -> float:
        """Cross-section area A (m²)."""
        return np.pi * (self.ro**2 - self.ri**2)

    @property
    def second_moment(self) -> float:
        """Area second moment I = Ix = Iy about a diameter (m⁴)."""
        return np.pi * (self.ro**4 - self.ri**4) / 4.0

    @property
    def polar_moment(self) -> float:
        """Polar moment J = 2I, also the exact torsion constant of a circular tube (m⁴)."""
        return 2.0 * self.second_moment

    @property
    def mass(self) -> float:
        return self.density * self.area * self.length

    @property
    def centre_of_mass(self) -> np.ndarray:
        return np.array([0.0, 0.0, 0.5 * self.length])

    def inertia_about_cm(self) -> np.ndarray:
        """Inertia tensor about the centre of mass in the body frame (kg·m²), positive diagonal,
        products of inertia with the minus sign included (I = ∫ρ(|r|²1 − r rᵀ) dV)."""
        return hollow_cylinder_inertia(self.mass, self.ri, self.ro, self.length)

    def rigid_mass_about(self, point) -> np.ndarray:
        """The exact 6 × 6 rigid-body mass about ``point`` (body frame, m), DOF order
        (tx, ty, tz, rx, ry, rz): for rigid motion u(x) = u_P + θ × (x − P),
        M = ∫ρ Gᵀ G dV with G = [1, −S(x − P)] — mass, first moments and the inertia tensor
        by the parallel-axis theorem (``brm_kernel.rigid_body``). Units: kg, kg·m, kg·m²."""
        return rigid_mass_matrix(self.mass, self.centre_of_mass - np.asarray(point, dtype=float),
                                 self.inertia_about_cm())

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in
                ("name", "inner_diameter", "outer_diameter", "length", "youngs_modulus", "poisson_ratio", "density")}


def preset(name: str) -> HollowCylinder:
    """The telescope ``name`` ("transmitter" or "receiver") with the Figure 11 geometry and
    material of ``brm_kernel.thesis.FIGURE11`` (its printed mass is not used)."""
    require(name in FIGURE11, "body", name, f"one of {sorted(FIGURE11)}")
    p = FIGURE11[name]
    return HollowCylinder(name, p.inner_diameter_m, p.outer_diameter_m, p.length_m, p.youngs_modulus_pa,
                          p.poisson_ratio, p.density_kg_m3)


def transmitter() -> HollowCylinder:
    """The transmit telescope of Figure 11."""
    return preset("transmitter")


def receiver() -> HollowCylinder:
    """The receive telescope of Figure 11."""
    return preset("receiver")
