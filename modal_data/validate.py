"""The schema of a modal-set file and its checks: one implementation, used by the reader, the
writer (which refuses to write a set the reader would refuse) and :func:`validate`.

A set named ``<name>`` is ``<dir>/<name>.json`` plus, for sets with mode shapes,
``<name>.npz`` (phi_E, phi_R, points, cells; no pickle), ``<name>.vtu`` and ``<name>.csv``,
each named with its SHA-256 in the JSON (keys ``arrays`` and ``exports``; ``null`` for the
thesis set, which has no shapes).

Units are SI and stated per quantity (``UNITS``); conventions (``CONVENTIONS``) are restated in
every file and must match exactly. Thesis Eq 12–13 define Φ_E (unit modal mass,
Φ_Eᵀ M_II Φ_E = I), M_AE (n_modes × columns) and M_AR (6 × 6 about the coupling point).

:func:`validate` returns every :class:`Finding` (severity ``error``, ``warning`` or ``info``)
and never raises; the reader raises :class:`ModalDataError` on the first error.
"""

import csv
import hashlib
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brm_kernel.errors import ModalDataError
from modal_data.mac import SIGN_TIE_RTOL, effective_mass_fraction, mode_signs
from modal_data.mode_types import FE_MODE_TYPES, classify_modes
from modal_data.modal_set import DOF_NAMES, SCHEMA_NAME, SCHEMA_VERSION
from brm_kernel.safe_read import MAX_JSON_BYTES, MAX_NPZ_BYTES, SafeReadError, npz_arrays, parse_json

IMPORTED = ("op4", "dmig", "mat", "extse")  # the sources of imported Craig–Bampton models (modal_data.formats readers)
SOURCES = ("fem", "thesis", *IMPORTED)
# The model of a source other than "fem"; an FE set's model is its element family (fem's
# registry, which this contract does not know): checked against the set's own mesh.family.
MODELS = {"thesis": ("thesis",), **{s: ("craig_bampton",) for s in IMPORTED}}
FRAMES = ("body", "B")  # the body frame of the set; the system body frame {B} of the thesis
N_COMP = (3, 6)  # components per node of the shapes: tx ty tz, or tx ty tz rx ry rz (= mesh.dofs_per_node)
NODES_PER_CELL = {"line": 2, "line3": 3, "quad": 4, "quad8": 8, "quad9": 9,
                  "hexahedron": 8, "hexahedron20": 20, "hexahedron27": 27}
ARRAY_NAMES = ("cells", "phi_E", "phi_R", "points")


UNITS = {
    "coordinates": "m",
    "points": "m",
    "frequencies_hz": "Hz",
    "omega_rad_s": "rad/s",
    "generalized_mass": "1 (unit modal mass: Phi_E^T M_II Phi_E = I)",
    "generalized_stiffness": "1/s^2 (= omega^2 for unit modal mass)",
    "M_AE": "kg^(1/2) (tx ty tz columns), kg^(1/2)*m (rx ry rz columns)",
    "M_AR": "kg (translation block), kg*m (translation-rotation blocks), kg*m^2 (rotation block)",
    "phi_E": "m*kg^(-1/2) (tx ty tz), rad*kg^(-1/2) (rx ry rz)",
    "phi_R": "per unit interface DOF (m or rad): m (tx ty tz), rad (rx ry rz)",
    "effective_mass_fraction": "1",
    "geometry": "m",
    "material": "youngs_modulus Pa, poisson_ratio 1, density kg/m^3",
}
CONVENTIONS = {
    "dof_order": list(DOF_NAMES),
    "body_frame": "t3 along telescope axis, base face z=0",
    "normalization": "Phi_E^T M_II Phi_E = I",
    "inertia_tensor": "I = ∫ρ(|r|²1 − r rᵀ)dV, products of inertia carry the minus sign inside the matrix",
    "mode_sign_rule": (
        "in each mode of phi_E the largest-magnitude component is positive; components within "
        f"relative {SIGN_TIE_RTOL:g} of the largest are tied and the lowest flat index "
        "(node-major, component-minor) wins; the mode's M_AE row carries the same sign"),
    "array_layout": ("phi_E (n_modes, n_nodes, n_comp), phi_R (6, n_nodes, n_comp) with rows in "
                     "dof_order; n_comp 6 (tx ty tz rx ry rz) or 3 (tx ty tz); zero at fixed DOF"),
    "coupling": ("Eq 13: M_AE = Phi_E^T M_II Phi_R + Phi_E^T M_IA (row = mode, columns = "
                 "coupling.columns), M_AR 6x6 in dof_order, both about coupling.point in coupling.frame"),
    "effective_mass_fraction": ("per_mode[k, j] = M_AE[k, j]^2 / M_AR[j, j]; cumulative = "
                                "running sum over modes"),
}
REQUIRED_KEYS = (
    "schema", "name", "body", "model", "source", "units", "conventions", "geometry", "material",
    "mesh", "attachment", "coupling", "frequencies_hz", "omega_rad_s", "generalized_mass",
    "generalized_stiffness", "M_AE", "M_AR", "mode_types", "effective_mass_fraction", "checks",
    "provenance", "arrays", "exports", "content_sha256",
)
DICT_KEYS = ("geometry", "material", "mesh", "attachment", "checks", "provenance")
EXPORTS = ("csv", "vtu")

RTOL_OMEGA = 1e-12
MAX_MAGNITUDE = 1e100  # SI values of a set (ω² ≲ 1e10, M_AR ≲ 1e9) stay far below; products stay finite
RTOL_UNIT_MASS = 1e-8
RTOL_STIFFNESS = 1e-8
RTOL_SYMMETRY = 1e-10
RTOL_RESIDUAL_MASS = 1e-9
ATOL_FRACTION = 1e-9
# M_AR against geometry × material: the FE mass of the coarsest sensible mesh (a faceted
# circumference) is within a few per cent of the exact annulus; the centre of mass sits on the
# axis at L/2 by the mesh's symmetry (1e-13 L in practice).
RTOL_BODY_MASS = 0.05
RTOL_CENTRE_OF_MASS = 1e-6


def array_contents(arrays) -> list:
    """The ``arrays.contents`` entry describing npz ``arrays``: name, shape, dtype, by name."""
    return [{"name": k, "shape": list(arrays[k].shape), "dtype": arrays[k].dtype.str} for k in sorted(arrays)]


@dataclass(frozen=True)
class Finding:
    """One outcome of a check: the file, the key in it, the reason and ``severity``
    (``error`` = the set is refused, ``warning`` = readable but suspicious, ``info`` = a note)."""

    file: str
    key: str
    reason: str
    severity: str = "error"

    def __str__(self) -> str:
        return f"{self.severity}: {self.file}: {self.key}: {self.reason}"

    def to_error(self) -> ModalDataError:
        return ModalDataError(self.key, self.reason, file=self.file)


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


class _Report:
    """Collects findings; numeric getters return None (after recording why) when unusable."""

    def __init__(self, json_file: Path, array_file: Path | None):
        self.json_file = str(json_file)
        self.array_file = str(array_file) if array_file is not None else None
        self.findings: list[Finding] = []

    def add(self, key, reason, severity="error", file=None):
        self.findings.append(Finding(str(file or self.json_file), key, reason, severity))

    def array(self, doc, key, shape, label=None):
        """doc[key] as a finite float array of ``shape`` (None entries = any size), or None.
        ``label`` is the dotted key reported (default ``key``)."""
        label = label or key
        if key not in doc:
            return None  # reported as missing already
        try:
            if not _numbers_only(doc[key]):
                raise TypeError
            a = np.asarray(doc[key], dtype=float)
        except (TypeError, ValueError):  # null, text, objects, ragged lists
            self.add(label, "is not a rectangular array of numbers")
            return None
        if a.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, a.shape)):
            want = " × ".join("any" if s is None else str(s) for s in shape)
            self.add(label, f"has shape {a.shape}, expected ({want})")
            return None
        if not np.all(np.isfinite(a)):
            return None  # reported by _check_finite
        big = np.abs(a) > MAX_MAGNITUDE
        if big.any():
            self.add(label, f"holds {float(a[big][0])!r}; magnitudes above {MAX_MAGNITUDE:g} are not physical here "
                            "(and overflow the checks)")
            return None
        return a


def _numbers_only(node) -> bool:
    """True when every leaf of the nested list ``node`` is an int or float (not bool/None/str)."""
    if isinstance(node, list):
        return all(_numbers_only(v) for v in node)
    return isinstance(node, (int, float)) and not isinstance(node, bool)


def _check_finite(rep: _Report, node, path: str) -> None:
    """Every float in the JSON tree is finite (json.loads accepts NaN and Infinity)."""
    if isinstance(node, dict):
        for k, v in node.items():
            _check_finite(rep, v, f"{path}.{k}" if path else str(k))
    elif isinstance(node, list):
        bad = [i for i, v in enumerate(node) if isinstance(v, float) and not math.isfinite(v)]
        if bad:
            rep.add(path, f"contains NaN/Inf at index {bad[0]} ({node[bad[0]]!r}); all numbers must be finite")
        for v in node:
            if isinstance(v, (dict, list)):
                _check_finite(rep, v, path)
    elif isinstance(node, float) and not math.isfinite(node):
        rep.add(path, f"is {node!r}; all numbers must be finite")


def _rel_mismatch(a, b):
    """Index and relative difference of the worst entry of a vs b."""
    rel = np.abs(a - b) / np.maximum(np.abs(b), np.finfo(float).tiny)
    k = int(np.argmax(rel))
    return k, float(rel[k])


def _check_schema(rep, doc) -> bool:
    schema = doc.get("schema")
    if not isinstance(schema, dict):
        rep.add("schema", f"is {schema!r}; expected {{'name': {SCHEMA_NAME!r}, 'version': {SCHEMA_VERSION}}}")
        return False
    if schema.get("name") != SCHEMA_NAME:
        rep.add("schema.name", f"is {schema.get('name')!r}; expected {SCHEMA_NAME!r}")
        return False
    version = schema.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        rep.add("schema.version", f"is {version!r}; expected an integer from 1 to {SCHEMA_VERSION}")
        return False
    if version > SCHEMA_VERSION:
        rep.add("schema.version", f"is {version}, newer than the supported version {SCHEMA_VERSION}")
        return False
    return True


def _mesh(doc) -> dict:
    """The set's ``mesh`` block, or {} when it is not an object (reported by _check_checks)."""
    return doc["mesh"] if isinstance(doc.get("mesh"), dict) else {}


def _check_identity(rep, doc, json_file: Path):
    source, model, mesh = doc.get("source"), doc.get("model"), _mesh(doc)
    if "source" in doc and not (isinstance(source, str) and source in SOURCES):
        rep.add("source", f"is {source!r}; allowed: {list(SOURCES)}")
    elif "model" in doc and source != "fem" and not (isinstance(model, str) and model in MODELS[source]):
        rep.add("model", f"is {model!r}; allowed for source {source!r}: {list(MODELS[source])}")
    elif "model" in doc and source == "fem" and not (isinstance(model, str) and model):
        rep.add("model", f"is {model!r}; expected the element family's name, a non-empty string")
    elif "model" in doc and source == "fem" and "family" in mesh and mesh["family"] != model:
        rep.add("model", f"is {model!r} but mesh.family is {mesh['family']!r}; an FE set's model is its element family")
    if "dofs_per_node" in mesh and not (isinstance(mesh["dofs_per_node"], int) and mesh["dofs_per_node"] in N_COMP):
        rep.add("mesh.dofs_per_node", f"is {mesh['dofs_per_node']!r}; allowed: {list(N_COMP)}")
    for key in ("name", "body"):
        if key in doc and not (isinstance(doc[key], str) and doc[key]):
            rep.add(key, f"is {doc[key]!r}; expected a non-empty string")
    if isinstance(doc.get("name"), str) and doc["name"] != json_file.stem:
        rep.add("name", f"is {doc['name']!r} but the file is {json_file.name!r}; a set is <name>.json")


def _check_text_tables(rep, doc):
    for key, table in (("units", UNITS), ("conventions", CONVENTIONS)):
        got = doc.get(key)
        if key not in doc:
            continue
        if not isinstance(got, dict):
            rep.add(key, f"is {type(got).__name__}; expected an object")
            continue
        for k, v in table.items():
            if got.get(k) != v:
                rep.add(f"{key}.{k}", f"is {got.get(k)!r}; this reader knows only {v!r}")
        for k in sorted(set(got) - set(table)):
            rep.add(f"{key}.{k}", "is not a known entry; the reader would ignore it", "warning")


def _check_coupling(rep, doc):
    """Returns the column names, or None when unusable."""
    c = doc.get("coupling")
    if "coupling" not in doc:
        return None
    if not isinstance(c, dict) or set(c) != {"point", "coordinates", "frame", "columns"}:
        rep.add("coupling", f"is {c!r}; expected an object with keys point, coordinates, frame, columns")
        return None
    if not (isinstance(c["point"], str) and c["point"]):
        rep.add("coupling.point", f"is {c['point']!r}; expected a non-empty label such as 'A' or 'B*'")
    rep.array(c, "coordinates", (3,), "coupling.coordinates")
    if c["frame"] not in FRAMES:
        rep.add("coupling.frame", f"is {c['frame']!r}; allowed: {list(FRAMES)}")
    cols = c["columns"]
    if (not isinstance(cols, list) or not cols or any(x not in DOF_NAMES for x in cols)
            or sorted(cols, key=DOF_NAMES.index) != cols or len(set(cols)) != len(cols)):
        rep.add("coupling.columns", f"is {cols!r}; expected a non-empty subset of {list(DOF_NAMES)} in that order")
        return None
    return cols


def _check_spectrum(rep, doc):
    """Frequencies, ω, generalized mass and stiffness. Returns n_modes or None."""
    f = rep.array(doc, "frequencies_hz", (None,))
    if f is None:
        return None
    n = f.size
    if n == 0:
        rep.add("frequencies_hz", "is empty; a set has at least one mode")
        return None
    if np.any(f <= 0.0):
        k = int(np.argmax(f <= 0.0))
        rep.add("frequencies_hz", f"mode {k + 1} has {float(f[k])!r} Hz; cantilever frequencies must be positive")
    if np.any(np.diff(f) < 0.0):
        k = int(np.argmax(np.diff(f) < 0.0))
        rep.add("frequencies_hz", f"not ascending: mode {k + 2} ({float(f[k + 1])!r} Hz) is below mode {k + 1} ({float(f[k])!r} Hz)")
    omega = rep.array(doc, "omega_rad_s", (n,))
    if omega is not None:
        k, rel = _rel_mismatch(omega, 2.0 * np.pi * f)
        if rel > RTOL_OMEGA:
            rep.add("omega_rad_s", f"mode {k + 1}: {float(omega[k])!r} ≠ 2π·frequencies_hz (relative difference "
                                   f"{rel:.3g} > {RTOL_OMEGA:g})")
    gm = rep.array(doc, "generalized_mass", (n,))
    if gm is not None:
        k, rel = _rel_mismatch(gm, np.ones(n))
        if rel > RTOL_UNIT_MASS:
            rep.add("generalized_mass", f"mode {k + 1}: {float(gm[k])!r} ≠ 1 (relative {rel:.3g} > {RTOL_UNIT_MASS:g}) "
                                        f"but conventions.normalization claims Phi_E^T M_II Phi_E = I")
    gk = rep.array(doc, "generalized_stiffness", (n,))
    if gk is not None and omega is not None:
        k, rel = _rel_mismatch(gk, omega**2 * (gm if gm is not None else 1.0))
        if rel > RTOL_STIFFNESS:
            rep.add("generalized_stiffness", f"mode {k + 1}: {float(gk[k])!r} ≠ ω²·generalized_mass (relative "
                                             f"{rel:.3g} > {RTOL_STIFFNESS:g})")
    types = doc.get("mode_types")
    if "mode_types" in doc and not (isinstance(types, list) and len(types) == n
                                    and all(isinstance(t, str) and t for t in types)):
        rep.add("mode_types", f"is {types!r}; expected {n} non-empty strings, one per mode")
    return n


def _check_coupling_matrices(rep, doc, n, cols):
    """M_AE shape, M_AR symmetric positive definite, Σ effective mass ≤ M_AR, fractions."""
    M_AE = rep.array(doc, "M_AE", (n, len(cols))) if n is not None and cols is not None else None
    if "M_AR" not in doc:
        return
    if doc["M_AR"] is None:
        if doc.get("source") == "fem":
            rep.add("M_AR", "is null; an FE set carries its Eq 13 rigid mass (6 × 6)")
        else:
            rep.add("M_AR", "is null (the source gives no rigid mass): the check Σ_k M_AE,kᵀ M_AE,k ≤ M_AR "
                            "and the effective-mass fractions cannot be evaluated", "info")
        if doc.get("effective_mass_fraction", {}) != {}:
            rep.add("effective_mass_fraction", "is given but M_AR is null; fractions need M_AR, expected {}")
        return
    M_AR = rep.array(doc, "M_AR", (6, 6))
    if M_AR is None:
        return
    scale = float(np.max(np.abs(M_AR)))
    asym = float(np.max(np.abs(M_AR - M_AR.T)))
    if asym > RTOL_SYMMETRY * scale:
        rep.add("M_AR", f"is not symmetric: max |M_AR − M_ARᵀ| = {asym:.3g} > {RTOL_SYMMETRY:g}·max|M_AR|")
        return
    eig_min = float(np.linalg.eigvalsh(M_AR)[0])
    if eig_min <= 0.0:
        rep.add("M_AR", f"is not positive definite: smallest eigenvalue {eig_min:.6g}")
        return
    if M_AE is None:
        return
    idx = [DOF_NAMES.index(c) for c in cols]
    residual = M_AR[np.ix_(idx, idx)] - M_AE.T @ M_AE
    res_min = float(np.linalg.eigvalsh(0.5 * (residual + residual.T))[0])
    norm = float(np.linalg.norm(M_AR, 2))
    if res_min < -RTOL_RESIDUAL_MASS * norm:
        rep.add("M_AE", f"Σ effective mass exceeds M_AR: M_AR − Σ_k M_AE,kᵀ M_AE,k has eigenvalue {res_min:.6g} "
                        f"< −{RTOL_RESIDUAL_MASS:g}·‖M_AR‖ = {-RTOL_RESIDUAL_MASS * norm:.6g}")
        return
    _check_fractions(rep, doc, effective_mass_fraction(M_AE, M_AR, cols), n, len(cols))


def _check_fractions(rep, doc, expected, n, c):
    emf = doc.get("effective_mass_fraction")
    if "effective_mass_fraction" not in doc:
        return
    if not isinstance(emf, dict) or set(emf) != {"per_mode", "cumulative"}:
        rep.add("effective_mass_fraction", "expected {'per_mode': (n, c), 'cumulative': (n, c)}; compute it with "
                                           "modal_data.effective_mass_fraction(M_AE, M_AR, columns)")
        return
    for part in ("per_mode", "cumulative"):
        got = rep.array(emf, part, (n, c), f"effective_mass_fraction.{part}")
        if got is None:
            continue
        err = float(np.max(np.abs(got - expected[part])))
        if err > ATOL_FRACTION:
            rep.add(f"effective_mass_fraction.{part}", f"differs from M_AE²/diag(M_AR) by {err:.3g} > {ATOL_FRACTION:g}")


def _finite_array(node, shape):
    """``node`` as a finite float array of ``shape``, or None (the array checks report why)."""
    if not _numbers_only(node):
        return None
    try:
        a = np.asarray(node, dtype=float)
    except ValueError:  # ragged
        return None
    return a if a.shape == shape and np.all(np.isfinite(a)) and np.all(np.abs(a) <= MAX_MAGNITUDE) else None


def _positive_numbers(rep, doc, table, keys):
    """[doc[table][k] for k in keys] when each is a finite number > 0 (≥ 0 for the inner
    diameter: a solid rod); else an error naming the first that is not (the check needing them
    fails, it is not skipped) and None."""
    block = doc.get(table)
    for k in keys:
        v = block.get(k) if isinstance(block, dict) else None
        lowest = 0.0 if k == "inner_diameter" else math.ulp(0.0)
        if not (isinstance(v, (int, float)) and not isinstance(v, bool) and lowest <= v <= MAX_MAGNITUDE):
            rep.add(f"{table}.{k}", f"is {v!r}; an FE set states it as a finite number > 0 (inner_diameter ≥ 0; M_AR is "
                                    "checked against density × the hollow cylinder's volume)")
            return None
    return [float(block[k]) for k in keys]


def _check_cross(rep, doc):
    """The parts of a set that must agree with each other: the name with body and model (or
    source, for an imported set), the coupling point with the attachment, M_AR with the
    geometry and material of a hollow cylinder, the stored mode types with the types its own
    M_AE and M_AR give. A check whose input is missing or malformed fails (an error naming
    the input), it is never skipped."""
    body, model, source, name = (doc.get(k) for k in ("body", "model", "source", "name"))
    if all(isinstance(v, str) for v in (body, model, source, name)) and \
            name not in (f"{body}.{model}", f"{body}.{source}"):
        rep.add("name", f"is {name!r} but body and model say {f'{body}.{model}'!r}; a set is named "
                        "<body>.<model> (an imported one <body>.<source>)")
    c, att = doc.get("coupling"), doc.get("attachment")
    if isinstance(c, dict) and isinstance(att, dict) and "point_A" in att and att["point_A"] != c.get("coordinates"):
        rep.add("coupling.coordinates", f"is {c.get('coordinates')!r} but attachment.point_A is {att['point_A']!r}; "
                                        "the coupling is about the attachment point")
    if source != "fem":
        return
    M = _finite_array(doc.get("M_AR"), (6, 6))
    if M is None or M[0, 0] <= 0.0 or np.linalg.eigvalsh(0.5 * (M + M.T))[0] <= 0.0:
        rep.add("M_AR", "cannot be checked against the geometry, material and mode types: an FE set's M_AR is a "
                        "finite, symmetric positive definite 6 × 6 matrix")
        return
    geo = _positive_numbers(rep, doc, "geometry", ("inner_diameter", "outer_diameter", "length"))
    rho = _positive_numbers(rep, doc, "material", ("density",))
    point = _finite_array(c.get("coordinates") if isinstance(c, dict) else None, (3,))
    if point is None:
        rep.add("coupling.coordinates", "is not 3 finite numbers: the centre of mass cannot be checked")
    if geo is not None and geo[0] >= geo[1]:
        rep.add("geometry.inner_diameter", f"is {geo[0]!r}, not below outer_diameter = {geo[1]!r}")
    elif geo is not None and rho is not None and point is not None:
        di, do, length = geo
        exact = rho[0] * math.pi / 4.0 * (do**2 - di**2) * length
        rel = abs(M[0, 0] / exact - 1.0)
        if rel > RTOL_BODY_MASS:
            rep.add("M_AR", f"mass {M[0, 0]:.6g} kg differs from density × annulus volume = {exact:.6g} kg (geometry, "
                            f"material) by {rel:.3g} > {RTOL_BODY_MASS:g}")
        else:
            s_c = M[3:, :3] / M[0, 0]  # S(c), c = CM − coupling point
            cm = np.array([s_c[2, 1], s_c[0, 2], s_c[1, 0]]) + point
            err = float(np.max(np.abs(cm - [0.0, 0.0, 0.5 * length])))
            if err > RTOL_CENTRE_OF_MASS * length:
                rep.add("M_AR", f"first moments put the centre of mass at {cm.tolist()} m, not on the axis at "
                                f"L/2 = {0.5 * length:g} m (off by {err:.3g} m > {RTOL_CENTRE_OF_MASS:g}·L)")
    types = doc.get("mode_types")
    m_ae = _finite_array(doc.get("M_AE"), (len(types), 6)) if isinstance(types, list) and types else None
    if m_ae is None:
        rep.add("mode_types", "cannot be checked: an FE set has one mode type per mode and a finite M_AE "
                              "(n_modes × 6)")
        return
    expected = classify_modes(m_ae, M)
    for k, (a, b) in enumerate(zip(types, expected)):
        if a != b:
            known = isinstance(a, str) and a in FE_MODE_TYPES
            rep.add("mode_types", f"mode {k + 1} is stored as {a!r} but its M_AE and M_AR make it {b!r} "
                                  f"(modal_data.mode_types.classify_modes)" +
                                  ("" if known else f"; allowed types: {list(FE_MODE_TYPES)}"))
            break


def _check_checks(rep, doc):
    for key in DICT_KEYS:
        if key in doc and not isinstance(doc[key], dict):
            rep.add(key, f"is {type(doc[key]).__name__}; expected an object")
    checks = doc.get("checks")
    if isinstance(checks, dict):
        for name, c in sorted(checks.items()):
            if isinstance(c, dict) and c.get("passed") is False:
                rep.add(f"checks.{name}", f"the FE stage recorded a failed check: {c}", "warning")


def _check_arrays(rep, doc, arrays, n):
    """The npz contents: names, declared shapes, finiteness, mesh consistency, mode sign rule."""
    block = doc["arrays"]
    fa = rep.array_file
    model = doc.get("model")
    declared = block.get("contents")
    actual = array_contents(arrays)
    if declared != actual:
        rep.add("arrays.contents", f"declares {declared!r} but the file holds {actual!r}", file=fa)
        return
    if sorted(arrays) != list(ARRAY_NAMES):
        rep.add("arrays.contents", f"holds {sorted(arrays)}; expected exactly {list(ARRAY_NAMES)}", file=fa)
        return
    pts, cells, phi_E, phi_R = (arrays[k] for k in ("points", "cells", "phi_E", "phi_R"))
    for k in ("points", "phi_E", "phi_R"):
        if arrays[k].dtype.kind != "f":
            rep.add(k, f"has dtype {arrays[k].dtype}; expected float64", file=fa)
            return
        if not np.all(np.isfinite(arrays[k])):
            rep.add(k, f"contains {int(np.sum(~np.isfinite(arrays[k])))} NaN/Inf values", file=fa)
            return
    if pts.ndim != 2 or pts.shape[1] != 3:
        rep.add("points", f"has shape {pts.shape}; expected (n_nodes, 3)", file=fa)
        return
    n_nodes = pts.shape[0]
    cell_type = block.get("cell_type")
    if not (isinstance(cell_type, str) and cell_type in NODES_PER_CELL):
        rep.add("arrays.cell_type", f"is {cell_type!r}; allowed: {sorted(NODES_PER_CELL)}")
    elif cells.ndim != 2 or cells.shape[1] != NODES_PER_CELL[cell_type] or cells.dtype.kind not in "iu":
        rep.add("cells", f"has shape {cells.shape} and dtype {cells.dtype}; expected integer "
                         f"(n_elements, {NODES_PER_CELL[cell_type]}) for {cell_type}", file=fa)
    elif cells.size and (cells.min() < 0 or cells.max() >= n_nodes):
        rep.add("cells", f"node indices span [{cells.min()}, {cells.max()}]; expected [0, {n_nodes - 1}]", file=fa)
    # components per node: the set's own mesh.dofs_per_node (every FE set writes it); a file
    # without it may have either layout of N_COMP, the same in phi_E and phi_R
    n_comp = _mesh(doc).get("dofs_per_node")
    if not (isinstance(n_comp, int) and n_comp in N_COMP):
        n_comp = phi_E.shape[2] if phi_E.ndim == 3 and phi_E.shape[2] in N_COMP else None
    for k, rows in (("phi_E", n), ("phi_R", 6)):
        a = arrays[k]
        want = (rows, n_nodes, n_comp)
        if a.ndim != 3 or any(w is not None and w != s for w, s in zip(want, a.shape)) or a.shape[2] not in N_COMP:
            shown = tuple("?" if w is None else w for w in want)
            rep.add(k, f"has shape {a.shape}; expected {shown} (modes, points, components: mesh.dofs_per_node "
                       f"{n_comp!r} of model {model!r})", file=fa)
            return
    signs = mode_signs(phi_E)
    if np.any(signs < 0):
        k = int(np.argmax(signs < 0))
        rep.add("phi_E", f"mode {k + 1} violates conventions.mode_sign_rule (its leading component is negative); "
                         "apply modal_data.apply_mode_sign_rule before writing", file=fa)


def _arrays_block(doc):
    """The ``arrays`` block when it is well formed, else None."""
    block = doc.get("arrays")
    if (isinstance(block, dict) and set(block) == {"file", "sha256", "cell_type", "contents"}
            and block["file"] == f"{doc.get('name')}.npz"):
        return block
    return None


def _exports_block(doc):
    """The ``exports`` block when it is well formed, else None."""
    exports = doc.get("exports")
    if isinstance(exports, dict) and set(exports) == set(EXPORTS) and all(
            isinstance(v, dict) and set(v) == {"file", "sha256"} and v["file"] == f"{doc.get('name')}.{k}"
            for k, v in exports.items()):
        return exports
    return None


def _check_blocks(rep, doc):
    """Structure of the ``arrays`` and ``exports`` blocks (null = no shapes)."""
    if doc.get("arrays") is not None and _arrays_block(doc) is None:
        rep.add("arrays", f"is {doc['arrays']!r}; expected null or {{file: <name>.npz, sha256, cell_type, contents}}")
    if doc.get("exports") is not None and _exports_block(doc) is None:
        rep.add("exports", f"is {doc['exports']!r}; expected null or {{csv|vtu: {{file: <name>.<ext>, sha256}}}}")
    if "exports" in doc and (doc.get("arrays") is None) != (doc["exports"] is None):
        rep.add("exports", "must be given exactly when arrays are: the VTU and CSV of a set with shapes are part of it")


def check_document(doc: dict, arrays: dict | None, json_file, array_file=None) -> list[Finding]:
    """All findings for a parsed JSON ``doc`` and its loaded ``arrays`` (None = none loaded).
    File-level checks (existence, checksums) are the loader's; this is shared with the writer."""
    json_file = Path(json_file)
    rep = _Report(json_file, array_file)
    if not isinstance(doc, dict):
        rep.add("<root>", f"is {type(doc).__name__}; expected a JSON object")
        return rep.findings
    if not _check_schema(rep, doc):
        return rep.findings
    for key in REQUIRED_KEYS:
        if key not in doc:
            rep.add(key, "is missing")
    for key in sorted(set(doc) - set(REQUIRED_KEYS)):
        rep.add(key, "is not a known key; the reader ignores it", "warning")
    _check_finite(rep, doc, "")
    _check_identity(rep, doc, json_file)
    _check_text_tables(rep, doc)
    cols = _check_coupling(rep, doc)
    n = _check_spectrum(rep, doc)
    _check_coupling_matrices(rep, doc, n, cols)
    _check_cross(rep, doc)
    _check_checks(rep, doc)
    _check_blocks(rep, doc)
    if arrays is not None and _arrays_block(doc) is not None:
        _check_arrays(rep, doc, arrays, n)
    return rep.findings


def _load_arrays(rep: _Report, base: Path, block) -> dict | None:
    """Read the npz named in ``block`` from ``base``: existence, checksum, the safe reader's
    limits (headers checked before allocation, no pickle). None when unusable."""
    path = base / str(block["file"])
    shown = rep.array_file
    if not path.is_file():
        rep.add("arrays.file", f"names {block['file']!r}, which does not exist", file=shown)
        return None
    if path.stat().st_size > MAX_NPZ_BYTES:
        rep.add("arrays.file", f"is {path.stat().st_size} bytes; at most {MAX_NPZ_BYTES} allowed", file=shown)
        return None
    data = path.read_bytes()  # read once: hashed and parsed from the same bytes
    digest = sha256(data)
    if digest != block["sha256"]:
        rep.add("arrays.sha256", f"checksum mismatch: file has {digest}, JSON says {block['sha256']!r}", file=shown)
    if data[:6] == b"\x93NUMPY":  # a bare .npy holds one array, not the set
        rep.add("arrays.file", "is not a readable npz archive (it is a single .npy array)", file=shown)
        return None
    try:
        return npz_arrays(data)
    except SafeReadError as e:
        key = "arrays.contents" if "pickle" in str(e) or "header" in str(e) else "arrays.file"
        rep.add(key, f"cannot be read: {e}" if key == "arrays.contents" else f"is not a readable npz archive: {e}",
                file=shown)
    return None


def _check_exports(rep: _Report, base: Path, exports: dict) -> None:
    for k in EXPORTS:
        path = base / exports[k]["file"]
        shown = Path(rep.json_file).parent / exports[k]["file"]
        if not path.is_file():
            rep.add(f"exports.{k}.file", f"names {exports[k]['file']!r}, which does not exist", file=shown)
        elif sha256(path.read_bytes()) != exports[k]["sha256"]:
            rep.add(f"exports.{k}.sha256", "checksum mismatch: the file is not the one this JSON was written with",
                    file=shown)


def _check_exports_agree(rep: _Report, base: Path, doc: dict, arrays: dict) -> None:
    """The CSV and the VTU beside a set (each checksummed in the JSON) hold what the JSON and
    the npz hold: a consistent edit of frequencies, M_AE or the shapes, checksums recomputed,
    still disagrees with them. Called on a set with no error finding."""
    import meshio

    from modal_data.export import field_data_xml, mode_columns, vtu_mesh
    from modal_data.io import _modal_set

    ms = _modal_set(doc, arrays)
    exports = doc["exports"]
    shown = {k: Path(rep.json_file).parent / exports[k]["file"] for k in EXPORTS}
    want = mode_columns(ms)  # the CSV's columns, without pandas (reading a set is on every command's path)
    try:
        rows = list(csv.reader(io.StringIO((base / exports["csv"]["file"]).read_text(encoding="utf-8"))))
        got = np.array(rows[1:], dtype=object)
        same = (rows[0] == list(want) and got.shape == (len(want["mode"]), len(want))
                and list(got[:, list(want).index("type")]) == list(want["type"])
                and all(np.allclose(got[:, j].astype(float), np.asarray(want[col], float), rtol=1e-12, atol=0.0)
                        for j, col in enumerate(want) if col != "type"))
    except (OSError, UnicodeDecodeError, IndexError, ValueError):
        same = False
    if not same:
        rep.add("exports.csv", "disagrees with the JSON (mode, frequency, ω, type or effective-mass fraction): "
                               "the set was edited after it was written", file=shown["csv"])
    vtu = base / exports["vtu"]["file"]
    try:
        same = field_data_xml(ms).encode() in vtu.read_bytes()
        if same:
            mesh, ref = meshio.read(vtu, file_format="vtu"), vtu_mesh(ms)
            same = np.array_equal(mesh.points, ref.points) and set(mesh.point_data) == set(ref.point_data) and all(
                np.array_equal(mesh.point_data[k], v) for k, v in ref.point_data.items())
    except Exception:  # noqa: BLE001 — meshio's errors on a file that is not its VTU are many
        same = False
    if not same:
        rep.add("exports.vtu", "disagrees with the JSON and the npz (frequencies, ω, mode types, points or shapes): "
                               "the set was edited after it was written", file=shown["vtu"])


# How a set's JSON is serialized: the writer's bytes (modal_data.io) and the content checksum
# below must use the same settings, or every set would fail its own checksum.
JSON_FORMAT = {"indent": 1, "sort_keys": True, "ensure_ascii": False}


def content_digest(doc: dict) -> str:
    """SHA-256 of the document's own content: its canonical JSON (the writer's bytes) without
    the ``content_sha256`` key itself. Any edit of any value changes it."""
    body = {k: v for k, v in doc.items() if k != "content_sha256"}
    return sha256(json.dumps(body, **JSON_FORMAT).encode("utf-8"))


def load(path) -> tuple[dict | None, dict | None, list[Finding]]:
    """(doc, arrays, findings) of the set whose JSON is ``path``; doc is None if unreadable.
    The directory is resolved once, so the JSON and the files it names come from one
    generation even while a writer swaps the directory (brm_kernel.atomic)."""
    json_file = Path(path)
    rep = _Report(json_file, None)
    if not json_file.is_file():
        rep.add("<file>", "does not exist (a set is complete only when its JSON exists)")
        return None, None, rep.findings
    base = json_file.parent.resolve()
    try:
        size = (base / json_file.name).stat().st_size
        if size > MAX_JSON_BYTES:
            raise SafeReadError(f"{size} bytes; at most {MAX_JSON_BYTES} allowed")
        doc = parse_json((base / json_file.name).read_bytes())
    except (OSError, SafeReadError) as e:
        rep.add("<file>", f"cannot be read as UTF-8 JSON ({e})")
        return None, None, rep.findings
    arrays = None
    array_file = json_file.parent / f"{doc.get('name')}.npz" if isinstance(doc, dict) else None
    files = _Report(json_file, array_file)
    if isinstance(doc, dict) and _check_schema(_Report(json_file, None), doc):
        if _arrays_block(doc) is not None:
            arrays = _load_arrays(files, base, doc["arrays"])
        if _exports_block(doc) is not None:
            _check_exports(files, base, doc["exports"])
    findings = files.findings + check_document(doc, arrays, json_file, array_file)
    if arrays is not None and _exports_block(doc) is not None and not [f for f in findings if f.severity == "error"]:
        _check_exports_agree(files, base, doc, arrays)
        findings += [f for f in files.findings if f not in findings]
    if isinstance(doc, dict) and "content_sha256" in doc and doc["content_sha256"] != content_digest(doc):
        files.add("content_sha256", "does not match the document's content: the JSON was edited after it was "
                                    "written (rewrite it with modal_data.write_modal_set)")
        findings.append(files.findings[-1])
    return doc, arrays, findings


def validate(path) -> list[Finding]:
    """Every finding for the set whose JSON is ``path`` (``<dir>/<name>.json``); never raises:
    a failure of the checks themselves is an error finding with key ``<checker>``."""
    try:
        return load(path)[2]
    except Exception as e:  # the checks' own failure is a finding too
        return [Finding(str(path), "<checker>", f"the file could not be checked ({type(e).__name__}: {e})")]
