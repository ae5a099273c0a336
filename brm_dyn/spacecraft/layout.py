"""Where the two telescopes sit in the spacecraft (thesis Eq 14, II.B.1).

A layout gives, for each body (``transmitter`` = τ, ``receiver`` = ρ): ``origin_m``, the
position (m) of its FE body frame's origin (base centre) relative to B*, in {B} components at
gimbal angle α = 0, and ``attachment_m``, its attachment point A in its own body frame (m).
Body frames are parallel to {B} (transmitter) and to ρ (receiver). The gimbal axis is t1
through B* (``[gimbal] axis = "t1"``, the only axis the thesis's Eq 18 supports).

Consequences used by brm_dyn.spacecraft.transforms and brm_dyn.spacecraft.inertia:
- a body point with body-frame coordinates ξ sits at origin_m + ξ, in t components for τ and
  in ρ components for ρ at every α (the receiver turns about an axis through B*), so the
  Eq 14 vectors r^{B*τ} (t frame) and r^{B*ρ} (ρ frame) are fixed in their own frames;
- B* = Σ m_b (origin_b + A_b + c_b) / Σ m_b (c_b = CM − A from M_AR) must be the origin
  within ``com_tolerance_m`` and the receiver CM must lie on the t1 axis (y = z = 0), so B*
  does not move with α. Otherwise LayoutError names the key.

The default layout is ``brm_dyn/data/default_layout.toml`` (each number with its reason): the
two CMs ``DEFAULT_CM_SPACING_M`` apart on t1 for the Figure 11 masses. A user passes their own
TOML path to ``load_layout``. :func:`layout_for_bodies` gives a run its layout before any FE
solve: the default rule applied to the run's own masses (so a changed density moves the bodies
and B* stays at the origin by construction), or the user's file checked against those masses.
"""

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from brm_dyn.errors import LayoutError, check
from brm_kernel.safe_read import SafeReadError, read_toml

BODIES = ("transmitter", "receiver")
GIMBAL_AXES = ("t1",)
_TOP_KEYS = {"com_tolerance_m", "gimbal", *BODIES}
_BODY_KEYS = {"origin_m", "attachment_m"}
MAX_COORDINATE_M = 1e3  # a spacecraft layout, in metres (and far from float overflow)
DEFAULT_CM_SPACING_M = 3.0  # default_layout.toml: clears the receiver's sweep (2 × OD/2 = 2.36 m)


@dataclass(frozen=True)
class BodyPlacement:
    """origin_m: body-frame origin relative to B* ({B} components at α = 0, m);
    attachment_m: the attachment point A in the body frame (m)."""

    origin_m: np.ndarray
    attachment_m: np.ndarray


@dataclass(frozen=True)
class Layout:
    """The spacecraft layout (module docstring). ``source`` names the file it came from."""

    transmitter: BodyPlacement
    receiver: BodyPlacement
    gimbal_axis: str = "t1"
    com_tolerance_m: float = 1e-4
    source: str = "<object>"

    def placement(self, body: str) -> BodyPlacement:
        check(body in BODIES, LayoutError, "body", body, f"one of {BODIES}")
        return getattr(self, body)

    def attachment_position(self, body: str) -> np.ndarray:
        """Eq 14/15: the vector B* → A of ``body`` (m), in t components for the transmitter and
        in ρ components for the receiver (constant in α)."""
        p = self.placement(body)
        return p.origin_m + p.attachment_m

    def cm_position(self, body: str, rigid) -> np.ndarray:
        """B* → CM of ``body`` (m) in its own frame; ``rigid`` is its RigidBody about A."""
        return self.attachment_position(body) + rigid.cm_offset_m

    def check_centre_of_mass(self, rigid: dict) -> np.ndarray:
        """Raise LayoutError unless B* (from the bodies' masses, ``rigid`` = {body: RigidBody
        about A}) is at the origin and the receiver CM is on the gimbal axis t1, both within
        ``com_tolerance_m``. Returns B* ({B}, m) as computed."""
        for body in BODIES:
            check(body in rigid, LayoutError, "rigid bodies", sorted(rigid), f"all of {BODIES}")
        tol = self.com_tolerance_m
        r_rho = self.cm_position("receiver", rigid["receiver"])
        off_axis = math.hypot(r_rho[1], r_rho[2])
        check(off_axis <= tol, LayoutError, "receiver.origin_m (receiver CM off the gimbal axis t1"
              f" by {off_axis:.3e} m; CM at {r_rho.tolist()} m)", self.receiver.origin_m.tolist(),
              f"y, z of origin_m + attachment_m + CM offset within {tol} m of 0")
        masses = {b: rigid[b].mass_kg for b in BODIES}
        b_star = sum(masses[b] * self.cm_position(b, rigid[b]) for b in BODIES) / sum(masses.values())
        err = float(np.linalg.norm(b_star))
        check(err <= tol, LayoutError, f"transmitter.origin_m / receiver.origin_m (B* from the "
              f"masses {masses} kg is at {b_star.tolist()} m, {err:.3e} m from the origin)",
              [self.transmitter.origin_m.tolist(), self.receiver.origin_m.tolist()],
              f"positions with the mass-weighted CM within com_tolerance_m = {tol} m of 0")
        return b_star


def default_layout_path() -> Path:
    return Path(str(resources.files("brm_dyn") / "data" / "default_layout.toml"))


def _vector(table: dict, key: str, where: str, default=None) -> np.ndarray:
    value = table.get(key, default)
    check(value is not None, LayoutError, f"{where}.{key}", "missing", "a list of 3 numbers (m)")
    ok = (isinstance(value, (list, tuple)) and len(value) == 3
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) and abs(v) <= MAX_COORDINATE_M
                  for v in value))
    check(ok, LayoutError, f"{where}.{key}", value, f"a list of 3 numbers within ±{MAX_COORDINATE_M:g} m")
    return np.array(value, dtype=float)


def layout_from_dict(data: dict, source: str = "<dict>") -> Layout:
    """Validate the parsed TOML ``data`` (keys: com_tolerance_m, [gimbal], [transmitter],
    [receiver]) and build the Layout. Raises LayoutError naming the offending key."""
    for key in data:
        check(key in _TOP_KEYS, LayoutError, f"{source}: key {key!r}", data[key],
              f"top-level keys {sorted(_TOP_KEYS)} (bodies: {BODIES})")
    tol = data.get("com_tolerance_m", 1e-4)
    check(isinstance(tol, (int, float)) and not isinstance(tol, bool) and math.isfinite(tol)
          and tol > 0, LayoutError, f"{source}: com_tolerance_m", tol, "a finite number > 0 (m)")
    gimbal = data.get("gimbal", {})
    check(isinstance(gimbal, dict) and set(gimbal) <= {"axis"}, LayoutError, f"{source}: gimbal",
          gimbal, "a table with the single key 'axis'")
    axis = gimbal.get("axis", "t1")
    check(axis in GIMBAL_AXES, LayoutError, f"{source}: gimbal.axis", axis, f"one of {GIMBAL_AXES}")
    placements = {}
    for body in BODIES:
        table = data.get(body)
        check(isinstance(table, dict), LayoutError, f"{source}: [{body}]", table,
              f"a table with keys {sorted(_BODY_KEYS)}")
        for key in table:
            check(key in _BODY_KEYS, LayoutError, f"{source}: {body}.{key}", table[key],
                  f"keys {sorted(_BODY_KEYS)}")
        placements[body] = BodyPlacement(_vector(table, "origin_m", f"{source}: {body}"),
                                         _vector(table, "attachment_m", f"{source}: {body}",
                                                 default=[0.0, 0.0, 0.0]))
    return Layout(placements["transmitter"], placements["receiver"], axis, float(tol), source)


def load_layout(path=None) -> Layout:
    """Read a layout TOML (brm_kernel.safe_read.read_toml: size, UTF-8, nesting refused first).

    Parameters
    ----------
    path : the TOML file (default: ``brm_dyn/data/default_layout.toml``).

    Returns
    -------
    Layout: each body's attachment point A, frame and centre of mass relative to B* (m), {B}
    components for the transmitter, ρ components for the receiver (Eq 14). Raises LayoutError
    naming the key for a malformed file."""
    path = default_layout_path() if path is None else Path(path)
    check(path.is_file(), LayoutError, "layout path", str(path), "an existing TOML file")
    try:
        data = read_toml(path)
    except SafeReadError as exc:
        raise LayoutError(f"layout path = {str(path)!r} is not allowed: {exc}; allowed: a UTF-8 TOML "
                          "file with [transmitter] and [receiver] tables") from None
    return layout_from_dict(data, source=str(path))


def side_by_side_layout(masses: dict, cm_offsets: dict, spacing_m: float = 3.0,
                        attachments: dict | None = None, com_tolerance_m: float = 1e-4) -> Layout:
    """The default arrangement for any masses: both CMs on t1, ``spacing_m`` apart, B* at the
    origin (used for sensitivity studies and tests). ``masses``: {body: kg};
    ``cm_offsets``: {body: CM − A in the body frame, m}; ``attachments``: {body: A, m}."""
    check(math.isfinite(spacing_m) and spacing_m > 0, LayoutError, "spacing_m", spacing_m, "> 0 m")
    attachments = attachments or {b: np.zeros(3) for b in BODIES}
    for b in BODIES:
        m = masses.get(b) if isinstance(masses, dict) else None
        check(isinstance(m, (int, float, np.floating)) and not isinstance(m, bool) and 0 < m < math.inf, LayoutError,
              f"masses[{b!r}]", m, "a finite mass > 0 kg")
    m_t, m_r = masses["transmitter"], masses["receiver"]
    x = {"transmitter": -spacing_m * m_r / (m_t + m_r), "receiver": spacing_m * m_t / (m_t + m_r)}
    placements = {b: BodyPlacement(np.array([x[b], 0.0, 0.0]) - np.asarray(attachments[b], float)
                                   - np.asarray(cm_offsets[b], float),
                                   np.asarray(attachments[b], float)) for b in BODIES}
    return Layout(placements["transmitter"], placements["receiver"], "t1", com_tolerance_m,
                  f"side_by_side(spacing_m={spacing_m})")


def layout_for_bodies(rigid: dict, path=None, changed_by: str = "") -> Layout:
    """The layout of a run whose bodies have the rigid masses ``rigid`` ({body: RigidBody about
    its attachment point A = the body-frame origin}), checked before any FE solve.

    ``path`` None: the default rule (both CMs on t1, ``DEFAULT_CM_SPACING_M`` apart) placed from
    these masses, so B* is at the origin by construction. ``path`` given: that file, refused with
    a LayoutError unless B* from these masses is at its origin; ``changed_by`` (e.g. the body
    overrides of the run) is named in the message with what to change."""
    if path is None:
        lay = side_by_side_layout({b: rigid[b].mass_kg for b in BODIES},
                                  {b: rigid[b].cm_offset_m for b in BODIES}, DEFAULT_CM_SPACING_M)
        return Layout(lay.transmitter, lay.receiver, lay.gimbal_axis, lay.com_tolerance_m,
                      f"default layout from the bodies' masses (CMs {DEFAULT_CM_SPACING_M} m apart on t1)")
    layout = load_layout(path)
    try:
        layout.check_centre_of_mass(rigid)
    except LayoutError as e:
        hint = (f" — the masses follow from {changed_by}: move origin_m for them, or leave the layout out "
                "to place the bodies from their masses") if changed_by else ""
        raise LayoutError(f"{layout.source}: {e}{hint}") from None
    return layout
