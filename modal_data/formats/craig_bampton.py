"""The Craig–Bampton model at A: the canonical hand-off of one body to a system integrator.

Source: R. R. Craig, M. C. C. Bampton, "Coupling of substructures for dynamic analyses", AIAA J.
6 (1968); in the thesis's symbols (Eq 11–13) with the interface = the 6 DOF of point A and
unit modal mass:

    Mcb = [[M_AR, M_AEᵀ], [M_AE, I]],   Kcb = diag(0₆, ω²),   Bcb = diag(0₆, 2 ζ ω)

DOF table (NASTRAN's convention for an external superelement: b-set first, then q-set): the
boundary grid ``A`` (:data:`A_GRID_ID`) components 1–6 = tx ty tz rx ry rz (m, rad) in the body
frame, then one scalar point per mode, :data:`FIRST_SPOINT_ID` + k (component 0), modal
coordinates of unit modal mass. :class:`DofLayout` renumbers them (grid id, first SPOINT,
component order) for an assembly that already uses those ids, and gives the table of a file that
has none (a NASTRAN-made OP4: its rows in NASTRAN's id order). Units SI (:data:`SI_UNITS`): Mcb in kg, kg·m, kg·m² and
kg^½, kg^½·m; Kcb in N/m, N/rad, N·m/rad and 1/s²; Bcb in 1/s on the modes.

``K_bb = 0`` because A is a single, statically determinate interface (the body is free when
A is free); ``K_bq = 0`` by the Craig–Bampton construction. Modal damping ζ per mode is an
option of the export (default 0, no damping stated in the data); the set itself carries none.

What it cannot carry: the mode shapes at the nodes (recover them from the modal set's npz),
the mode types, the mesh and the attachment region; the frame is implicit (the body frame).

:func:`from_craig_bampton` is the import: a pair in this layout (any DOF order: it is
re-sorted by the table) → a :class:`ModalSet` whose ``source`` names the format, refusing with
a :class:`ModalDataError` naming the reason: a missing interface DOF, a non-symmetric mass, a
stiffness that is not diag(0₆, ω²), a modal mass that is not identity (``normalize=True``
rescales a diagonal modal mass to 1 instead and says so in the provenance), missing units.
"""

from dataclasses import dataclass, field

import numpy as np

from brm_kernel.errors import ModalDataError, require
from modal_data.mac import effective_mass_fraction
from modal_data.formats.units import SI, UNIT_SYSTEMS, UnitSystem, convert_length, convert_matrix, unit_system
from modal_data.modal_set import DOF_NAMES, Coupling, ModalSet

A_GRID_ID = 1
FIRST_SPOINT_ID = 1001
SI_UNITS = SI.text
N_BOUNDARY = 6
MAX_DOF = N_BOUNDARY + 10_000  # an import's DOF table: refused above this before any matrix is built
IMPORT_MODEL = "craig_bampton"
IMPORTED_MODE_TYPE = "imported"  # the matrices do not say what a mode is
RTOL_SYMMETRY = 1e-10
RTOL_DIAGONAL = 1e-9
RTOL_UNIT_MASS = 1e-8


@dataclass(frozen=True)
class CraigBampton:
    """A Craig–Bampton pair with its DOF table (see module doc); arrays (6 + n, 6 + n).

    ``dof_table``: (6 + n, 2) int, rows (grid or scalar point id, component); ``point_a``: A in
    the body frame (m); ``units``: the unit system text (:data:`SI_UNITS`)."""

    name: str
    body: str
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    dof_table: np.ndarray
    point_a: tuple
    units: str = SI_UNITS
    damping_ratio: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def n_modes(self) -> int:
        return self.mass.shape[0] - N_BOUNDARY


@dataclass(frozen=True)
class DofLayout:
    """The NASTRAN numbering of the Craig–Bampton DOF: the interface grid A's id, the first
    SPOINT id (mode k is ``spoint_start + k``), and the order of A's six components in the
    matrices (``"123456"`` = tx ty tz rx ry rz). Grid and scalar-point ids share one id space,
    so the SPOINT range must not hold the grid id. Bad values raise :class:`ModalDataError`
    naming the option (``--interface-grid``, ``--spoint-start``, ``--interface-components``)."""

    interface_grid: int = A_GRID_ID
    spoint_start: int = FIRST_SPOINT_ID
    components: str = "123456"

    def __post_init__(self):
        for option, v in (("--interface-grid", self.interface_grid), ("--spoint-start", self.spoint_start)):
            require(isinstance(v, (int, np.integer)) and 1 <= v <= 99_999_999, option, v,
                    "an integer id in 1…99999999 (NASTRAN's small-field range)")
        require(sorted(str(self.components)) == list("123456"), "--interface-components", self.components,
                "a permutation of 123456 (the order of A's components 1-6 in the matrices)")

    def table(self, n_modes: int, *, nastran_order: bool = False) -> np.ndarray:
        """(6 + n, 2) int rows (id, component): A's components in :attr:`components` order, then
        the SPOINTs (component 0); ``nastran_order``: the rows sorted by id instead, as NASTRAN
        orders an a-set matrix it writes (A's rows stay together, at A's place)."""
        last = self.spoint_start + n_modes - 1
        require(not self.spoint_start <= self.interface_grid <= last, "--spoint-start", self.spoint_start,
                f"a range {self.spoint_start}…{last} of {n_modes} SPOINTs that leaves out the interface grid "
                f"{self.interface_grid} (grid and scalar point ids share one space)")
        grid = np.column_stack([np.full(N_BOUNDARY, self.interface_grid), [int(c) for c in self.components]])
        spoints = np.column_stack([self.spoint_start + np.arange(n_modes), np.zeros(n_modes, dtype=int)])
        blocks = [grid, spoints] if not nastran_order or self.interface_grid < self.spoint_start else [spoints, grid]
        return np.vstack(blocks).astype(np.int64)


def dof_table(n_modes: int, layout: DofLayout | None = None) -> np.ndarray:
    """(6 + n, 2) int: (A's grid id, components), then (SPOINT id, 0) per mode (:class:`DofLayout`;
    default GRID :data:`A_GRID_ID` 1–6, SPOINT :data:`FIRST_SPOINT_ID` + k)."""
    return (layout or DofLayout()).table(n_modes)


def modal_damping_ratios(n_modes: int, damping_ratio=None) -> np.ndarray:
    """ζ per mode, (n_modes,), dimensionless: ``damping_ratio`` (None = 0, a scalar for every
    mode, or one per mode); a negative or non-finite ζ raises :class:`ModalDataError`."""
    zeta = np.zeros(n_modes) if damping_ratio is None else np.asarray(damping_ratio, float)
    require(zeta.ndim == 0 or zeta.shape == (n_modes,), "damping_ratio", zeta.tolist(),
            f"one ζ for every mode or {n_modes} values, one per mode")
    zeta = np.broadcast_to(zeta, (n_modes,)).copy()
    require(np.all(np.isfinite(zeta)) and np.all(zeta >= 0.0), "damping_ratio", zeta.tolist(),
            "finite ζ ≥ 0 per mode (dimensionless)")
    return zeta


def craig_bampton(modal_set: ModalSet, damping_ratio=None, layout: DofLayout | None = None,
                  units: UnitSystem = SI) -> CraigBampton:
    """The Craig–Bampton pair of an FE ``modal_set`` about A (coupling point A, body frame,
    all six columns, M_AR present, unit modal mass); ``damping_ratio`` ζ per mode (scalar or
    (n,), dimensionless, ≥ 0; default 0); ``layout`` the DOF numbering (default GRID 1, SPOINT
    1001…; A's rows permuted to its component order); ``units`` the unit system written (the
    matrices and A's coordinates converted from the set's SI, :mod:`modal_data.formats.units`)."""
    ms = modal_set
    c = ms.coupling
    require(c.point == "A" and c.frame == "body" and tuple(c.columns) == DOF_NAMES and ms.M_AR is not None,
            f"{ms.name}.coupling", (c.point, c.frame, tuple(c.columns)),
            f"('A', 'body', {DOF_NAMES}) with a 6 × 6 M_AR — a Craig–Bampton model needs all 6 DOF at A")
    require(np.allclose(ms.generalized_mass, 1.0, rtol=0.0, atol=RTOL_UNIT_MASS), f"{ms.name}.generalized_mass",
            ms.generalized_mass.tolist(), "1 per mode (unit modal mass)")
    n = ms.n_modes
    zeta = modal_damping_ratios(n, damping_ratio)
    omega = ms.omega_rad_s
    mass = np.zeros((N_BOUNDARY + n, N_BOUNDARY + n))
    mass[:N_BOUNDARY, :N_BOUNDARY] = ms.M_AR
    mass[N_BOUNDARY:, :N_BOUNDARY] = ms.M_AE
    mass[:N_BOUNDARY, N_BOUNDARY:] = ms.M_AE.T
    mass[N_BOUNDARY:, N_BOUNDARY:] = np.eye(n)
    stiffness = np.diag(np.r_[np.zeros(N_BOUNDARY), omega**2])
    damping = np.diag(np.r_[np.zeros(N_BOUNDARY), 2.0 * zeta * omega])
    table = dof_table(n, layout)
    order = np.r_[table[:N_BOUNDARY, 1] - 1, np.arange(N_BOUNDARY, N_BOUNDARY + n)]  # rows in the layout's order
    mass, stiffness, damping = (convert_matrix(a[np.ix_(order, order)], table, SI, units)
                                for a in (mass, stiffness, damping))
    return CraigBampton(name=ms.name, body=ms.body, mass=mass, stiffness=stiffness, damping=damping,
                        dof_table=table, point_a=tuple(float(x) for x in convert_length(c.coordinates, SI, units)),
                        units=units.text, damping_ratio=zeta)


def refuse(source: str, key: str, reason: str, file=None):
    raise ModalDataError(f"{source}.{key}", reason, file=file)


def file_dof_table(source: str, stored, layout, n_dof: int, file=None) -> np.ndarray:
    """The DOF table of a file whose matrices are ``n_dof`` square: ``stored`` (the file's own
    table, e.g. OP4 ``DOFTAB``, or None) or the one ``layout`` gives (a :class:`DofLayout`, rows in
    NASTRAN's id order, or an (n_dof, 2) table such as a ``.pch``'s EXTRN). With both they must
    agree; with neither the file is refused, naming the options that supply one."""
    if layout is not None and not isinstance(layout, DofLayout):
        given = np.asarray(layout, dtype=np.int64).reshape(-1, 2)
    elif layout is not None:
        if n_dof <= N_BOUNDARY:
            refuse(source, "dof_table", f"cannot be built: the matrices are {n_dof} square, fewer than A's 6 DOF + 1 mode",
                   file)
        given = layout.table(n_dof - N_BOUNDARY, nastran_order=True)
    else:
        given = None
    if stored is None and given is None:
        refuse(source, "dof_table", "missing: the file has no DOF table; give the layout (--interface-grid N, "
                                    "--spoint-start M, --interface-components, or --dof-layout FILE.pch with an "
                                    "EXTRN entry)", file)
    if stored is not None:
        stored = _dof_table(source, stored, file)
        if given is not None and not np.array_equal(stored, given):
            refuse(source, "dof_table", f"the file's own table (grid {int(stored[stored[:, 1] != 0][0, 0])}, first "
                                        f"SPOINT {int(stored[stored[:, 1] == 0][:, 0].min())}) differs from the layout "
                                        "given; drop the layout options or fix them", file)
        return stored
    if given.shape[0] != n_dof:
        refuse(source, "dof_table", f"has {given.shape[0]} rows for {n_dof}-square matrices", file)
    return given


def _real_matrix(source: str, key: str, a, n_dof: int, file):
    """``a`` (dense or scipy.sparse) as a finite real float (n_dof, n_dof) array, or a refusal
    naming ``key``: complex, text, a struct or cell, another shape, NaN/Inf."""
    import scipy.sparse

    shape = a.shape if scipy.sparse.issparse(a) else np.shape(a) if isinstance(a, np.ndarray) else None
    if shape != (n_dof, n_dof):
        shown = shape if shape is not None else type(a).__name__
        refuse(source, key, f"is {shown}; expected a real ({n_dof}, {n_dof}) matrix matching the DOF table", file)
    a = a.toarray() if scipy.sparse.issparse(a) else a
    if a.dtype.kind == "c":
        refuse(source, key, "is complex; expected a real matrix (a mass or stiffness has no imaginary part)", file)
    if a.dtype.kind not in "biuf":
        refuse(source, key, f"holds {a.dtype} data (text, a struct or cells); expected a real matrix", file)
    a = a.astype(float)
    if not np.all(np.isfinite(a)):
        refuse(source, key, f"holds {int(np.sum(~np.isfinite(a)))} NaN/Inf entries; expected finite numbers", file)
    return a


def _dof_table(source: str, table, file) -> np.ndarray:
    """``table`` as (N, 2) integer rows (id, component), or a refusal naming dof_table."""
    t = np.asarray(table) if isinstance(table, (np.ndarray, list, tuple)) else np.asarray([])
    if t.dtype.kind not in "biuf" or t.size == 0 or t.size % 2 or t.size // 2 > MAX_DOF:
        refuse(source, "dof_table", f"has {t.size} {t.dtype} entries; expected (id, component) pairs of numbers, "
                                     f"at most {MAX_DOF} rows", file)
    t = t.astype(float).reshape(-1, 2)
    ok = ((t >= 0) & (t <= 2**31)).all(axis=1)  # False for NaN
    if not ok.all():
        bad = int(np.argmax(~ok))
        refuse(source, "dof_table", f"row {bad + 1} is {t[bad].tolist()}; expected non-negative integer ids and "
                                     "components", file)
    return np.rint(t).astype(np.int64)  # the formats store them as doubles


def _point(source: str, point_a, file) -> tuple:
    """A's coordinates as 3 finite floats, or a refusal naming point_a."""
    try:
        p = np.asarray(point_a, dtype=float).ravel()
    except (TypeError, ValueError):
        p = np.asarray([])
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        refuse(source, "point_a", f"is {np.asarray(point_a).tolist()!r}; expected A's 3 finite coordinates (m)", file)
    return tuple(float(x) for x in p)


def _validated(source: str, ms: ModalSet, file) -> ModalSet:
    """``ms`` if it passes the checks of every modal set (modal_data.validate, as the writer
    runs them: Σ M_AEᵀ M_AE ≤ M_AR, finite, shapes), else a refusal naming the check."""
    from modal_data.io import to_document
    from modal_data.validate import check_document

    doc, _ = to_document(ms)
    errors = [f for f in check_document(doc, None, f"{ms.name}.json") if f.severity == "error"]
    if errors:
        refuse(source, errors[0].key, f"{errors[0].reason} (the check every modal set passes)", file)
    return ms


def from_craig_bampton(mass, stiffness, table, *, source: str, body: str, units, point_a=None, file_point=None,
                       damping=None, normalize: bool = False, file=None, provenance: dict | None = None) -> ModalSet:
    """A :class:`ModalSet` (``source`` = the format, model ``craig_bampton``, name
    ``<body>.<source>``) from a Craig–Bampton pair: ``mass``/``stiffness``/``damping`` (N, N)
    in SI, ``table`` (N, 2) rows (id, component) with exactly one grid (components 1–6, the
    interface A) and N − 6 scalar points (component 0, modes in ascending id order),
    ``units`` the unit text, whose first word names a system of :mod:`modal_data.formats.units`
    (SI, mm-t-s, in-lbf-s: the matrices are converted to SI, stated in the provenance; another
    name is refused), ``file_point`` A's coordinates as the file states them (file units) or else
    ``point_a`` (m, body frame). Refusals (module doc) raise :class:`ModalDataError` naming the
    file, the key and the reason; the set returned has passed the checks of every modal set
    (:func:`_validated`)."""
    if units is None or not str(units).strip():
        refuse(source, "units", f"missing; the file states no unit system: give --units NAME (Python: units=NAME), "
                                f"NAME one of {', '.join(UNIT_SYSTEMS)}", file)
    system = unit_system(units, f"{source}.units", file)
    table = _dof_table(source, table, file)
    if file_point is not None:
        point_a = convert_length(file_point, system, SI)
    if point_a is None:
        refuse(source, "point_a", "missing: the file states no coordinates of A and none were given (m)", file)
    point_a = _point(source, point_a, file)
    n_dof = table.shape[0]
    mass, stiffness = (_real_matrix(source, k, a, n_dof, file) for k, a in (("mass", mass), ("stiffness", stiffness)))
    if system is not SI:  # matrices to SI before any check (the checks' tolerances are relative)
        mass, stiffness = (convert_matrix(a, table, system, SI) for a in (mass, stiffness))
        damping = None if damping is None else convert_matrix(damping, table, system, SI)
    spoint = table[:, 1] == 0
    grids = np.unique(table[~spoint, 0])
    if grids.size != 1:
        refuse(source, "dof_table", f"has interface grids {grids.tolist()}; expected exactly one (A, components 1–6)", file)
    comps = table[~spoint, 1]
    missing = sorted(set(range(1, 7)) - set(comps.tolist()))
    if missing or comps.size != N_BOUNDARY:
        refuse(source, "dof_table", f"interface DOF missing: grid {int(grids[0])} components {missing or comps.tolist()} "
                                     f"(expected 1–6 once each = {', '.join(DOF_NAMES)})", file)
    order = np.r_[np.flatnonzero(~spoint)[np.argsort(comps)], np.flatnonzero(spoint)[np.argsort(table[spoint, 0])]]
    M, K = mass[np.ix_(order, order)], stiffness[np.ix_(order, order)]
    n = n_dof - N_BOUNDARY
    if n < 1:
        refuse(source, "dof_table", "has no scalar point (modal coordinate); expected at least one mode", file)
    scale = float(np.max(np.abs(M)))
    asym = float(np.max(np.abs(M - M.T)))
    if asym > RTOL_SYMMETRY * scale:
        refuse(source, "mass", f"is not symmetric: max |M − Mᵀ| = {asym:.3g} > {RTOL_SYMMETRY:g}·max|M|", file)
    b, q = slice(0, N_BOUNDARY), slice(N_BOUNDARY, None)
    k_qq = K[q, q]
    k_scale = float(np.max(np.abs(np.diag(k_qq)))) or 1.0
    off = k_qq - np.diag(np.diag(k_qq))
    if np.max(np.abs(off)) > RTOL_DIAGONAL * k_scale:
        refuse(source, "stiffness", f"modal stiffness is not diagonal: max off-diagonal {np.max(np.abs(off)):.3g} "
                                     f"> {RTOL_DIAGONAL:g}·max diagonal", file)
    if max(np.max(np.abs(K[b, :])), np.max(np.abs(K[:, b]))) > RTOL_DIAGONAL * k_scale:
        refuse(source, "stiffness", "has interface stiffness (K_bb or K_bq ≠ 0); expected diag(0₆, ω²) for one "
                                     "statically determinate interface A", file)
    m_qq = M[q, q]
    m_diag = np.diag(m_qq)
    if np.any(m_diag <= 0.0) or np.max(np.abs(m_qq - np.diag(m_diag))) > RTOL_DIAGONAL * np.max(m_diag):
        refuse(source, "mass", "modal mass M_qq is not diagonal with positive entries; expected I (unit modal mass)", file)
    notes = dict(provenance or {})
    if np.max(np.abs(m_diag - 1.0)) > RTOL_UNIT_MASS:
        if not normalize:
            refuse(source, "mass", f"modal mass is not identity (diagonal {m_diag.min():.6g}…{m_diag.max():.6g}); "
                                    "pass normalize=True to rescale each mode to unit modal mass", file)
        notes["normalized"] = "each modal coordinate rescaled by 1/sqrt(m_qq) to unit modal mass"
        notes["original_modal_mass"] = m_diag.tolist()
    s = 1.0 / np.sqrt(m_diag)
    lam = np.diag(k_qq) * s**2
    if np.any(lam <= 0.0):
        refuse(source, "stiffness", f"modal stiffness has ω² = {float(lam.min())!r} ≤ 0; cantilever modes are elastic", file)
    M_AE = M[q, b] * s[:, None]
    M_AR = 0.5 * (M[b, b] + M[b, b].T)
    if damping is not None:
        c = _real_matrix(source, "damping", damping, n_dof, file)[np.ix_(order, order)][q, q]
        notes["damping_ratio"] = (np.diag(c) * s**2 / (2.0 * np.sqrt(lam))).tolist()
    by_frequency = np.argsort(lam, kind="stable")
    ids = table[order[N_BOUNDARY:], 0][by_frequency]
    notes.update({"format": source, "modal_dof_ids": ids.tolist(), "interface_grid": int(grids[0]), "units": str(units)})
    if system is not SI:
        notes["converted_to_SI"] = (f"from {system.name}: 1 length unit = {system.length_m!r} m, 1 mass unit = "
                                    f"{system.mass_kg!r} kg (modal_data.formats.units)")
    omega = np.sqrt(lam[by_frequency])
    M_AE = M_AE[by_frequency]
    return _validated(source, ModalSet(
        name=f"{body}.{source}", body=body, model=IMPORT_MODEL, source=source,
        frequencies_hz=omega / (2.0 * np.pi), generalized_mass=np.ones(n), generalized_stiffness=omega**2,
        M_AE=M_AE, M_AR=M_AR, mode_types=(IMPORTED_MODE_TYPE,) * n,
        coupling=Coupling(point="A", coordinates=tuple(float(x) for x in point_a), frame="body", columns=DOF_NAMES),
        effective_mass_fraction=effective_mass_fraction(M_AE, M_AR),
        attachment={"interface_dofs": [{"index": i, "dof": d, "node": "A"} for i, d in enumerate(DOF_NAMES)]},
        provenance=notes,
    ), file)
