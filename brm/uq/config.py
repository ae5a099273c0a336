"""Configuration of an uncertainty study (``python -m brm uq --config uq.toml``), SI units.

Every key is checked before any work: an unknown key, a value out of range, a distribution
whose support leaves the input's physical range (ρ ≤ 0, ν ≥ 0.5, …), bounds that make a
sample impossible (R_i ≥ R_o, a CM spacing that lets the bodies touch) or a sample count over
the stated limit raise :class:`ConfigError` (exit 2) naming the key, the value and the allowed
range. Keys (all optional but ``[inputs]``)::

    samples = 1000                 # N (montecarlo: N evaluations; sobol: N(D + 2), N a power of 2)
    seed = 0                       # numpy / SALib seed: the same seed gives the same table
    method = "montecarlo"          # or "sobol" (Saltelli design, SALib's Sobol estimators)
    models = ["solid"]             # element families: beam, shell, solid
    mesh = "coarse"                # coarse | default | fine
    n_modes = 10                   # cantilever modes per body kept (5..50); 2n are solved for the
                                   # free-free convergence estimate (brm.studies.truth)
    n_roots = 10                   # free-free roots reported per angle (1..2 n_modes)
    alpha_deg = [0, 45, 90, 135, 180]   # gimbal angles of the free-free roots, 0..180 deg
    frequency_scale = 1.0          # × every ω fed to the dynamics (free-free, control), as pipeline.py
    [attachment]                   # kind = "base" (the base face clamped to A, default) or
    kind = "elastic"               # "elastic": the wall inside a side patch on springs to A
    stiffness = 1e9                # N/m³ (fem.attachment.ElasticPatch); the patch fields as
    z_centre = 2.0                 # pipeline.py's side patch (brm.report.config.SIDE_KEYS)
    [controller]                   # present (or gain / tau uncertain): per-axis critical gains
    gain = 1e6                     # Eq 8 k, N·m (nominal)
    tau = 0.01                     # Eq 8 τ, s (nominal)
    sample_period = 0.02           # s: the sampled-data loop (zero-order hold)
    control_modes = 5              # modes per body in the linear model (1..n_modes)
    [inputs.E]                     # one table per uncertain input (brm.uq.distributions)
    distribution = "lognormal"
    median = 1e8
    sigma_ln = 0.1

Input names (:data:`INPUTS`): ``E`` (both bodies; or ``E_transmitter`` / ``E_receiver``, not
together with ``E``), ``nu`` (both), ``rho_transmitter``, ``rho_receiver``, ``inner_radius``,
``outer_radius``, ``length`` (both tubes: Figure 11 gives them one geometry),
``attachment_stiffness`` (needs ``attachment.kind = "elastic"``), ``spacing`` (the CM distance
along t1, brm_dyn.spacecraft.layout.side_by_side_layout), ``gain``, ``tau``. An input not listed keeps its
nominal value: Figure 11 (fem.body.preset), the attachment table, the 3.0 m spacing, the
controller table.
"""

import math
from dataclasses import dataclass, field
from pathlib import Path

from brm.uq.distributions import Distribution, distribution_from_table
from brm_dyn.control.laws import THESIS_TIME_CONSTANT_S
from brm_dyn.spacecraft.layout import BODIES, DEFAULT_CM_SPACING_M
from brm.report.config import (BODY_RANGES, DEFAULT_SIDE_PATCH, MESH_LEVELS, N_MODES_RANGE, SIDE_KEYS,
                               SIDE_RANGES, ConfigError, _is_int, _is_number, parse_models, read_toml)
from brm_kernel.errors import InputError
from fem.body import preset
from modal_data.modal_set import FREQUENCY_SCALE_ALLOWED, frequency_scale_ok
from fem.modes import MAX_MODES

METHODS = ("montecarlo", "sobol")
DEFAULT_ALPHA_DEG = (0.0, 45.0, 90.0, 135.0, 180.0)
# Evaluations a run may ask for: the scaled path costs ~30 ms each (bench/uq_speed.py), an FE
# sample a cantilever solve per model (~1 s on the coarse solid), both on 2 cores.
MAX_EVALUATIONS = 200_000
MAX_FE_EVALUATIONS = 5_000
MAX_ANGLES = 37  # 5° steps on [0, 180]
STIFFNESS_RANGE = (1e3, 1e18)  # N/m³ per unit wall area; the attachment study fitted ~1e9


@dataclass(frozen=True)
class InputSpec:
    """One uncertain input: its unit, physical range (SI, inclusive), whether a sample of it
    needs an FE solve (else the exact scaling of fem.scaling and the layout rule serve) and
    what it is."""

    unit: str
    range: tuple
    needs_fe: bool
    meaning: str


INPUTS = {
    "E": InputSpec("Pa", BODY_RANGES["youngs_modulus"], False, "Young's modulus of both bodies"),
    "nu": InputSpec("1", BODY_RANGES["poisson_ratio"], True, "Poisson ratio of both bodies"),
    "rho_transmitter": InputSpec("kg/m³", BODY_RANGES["density"], False, "transmitter density"),
    "rho_receiver": InputSpec("kg/m³", BODY_RANGES["density"], False, "receiver density"),
    "E_transmitter": InputSpec("Pa", BODY_RANGES["youngs_modulus"], False, "transmitter Young's modulus"),
    "E_receiver": InputSpec("Pa", BODY_RANGES["youngs_modulus"], False, "receiver Young's modulus"),
    "inner_radius": InputSpec("m", tuple(0.5 * v for v in BODY_RANGES["inner_diameter"]), True,
                              "inner radius R_i of both tubes"),
    "outer_radius": InputSpec("m", tuple(0.5 * v for v in BODY_RANGES["outer_diameter"]), True,
                              "outer radius R_o of both tubes"),
    "length": InputSpec("m", BODY_RANGES["length"], True, "length L of both tubes"),
    "attachment_stiffness": InputSpec("N/m³", STIFFNESS_RANGE, True, "the elastic patch's wall stiffness"),
    "spacing": InputSpec("m", (1e-3, 1e3), False, "distance of the bodies' CMs along t1"),
    "gain": InputSpec("N·m", (1e-3, 1e12), False, "Eq 8 gain k of every axis"),
    "tau": InputSpec("s", (1e-6, 1e2), False, "Eq 8 time constant τ of every axis"),
}
TOP_KEYS = ("samples", "seed", "method", "models", "mesh", "n_modes", "n_roots", "alpha_deg", "frequency_scale",
            "attachment", "controller", "inputs")
CONTROLLER_KEYS = {"gain": (1e-3, 1e12), "tau": (1e-6, 1e2), "sample_period": (1e-5, 10.0), "control_modes": None}
NOMINAL_CONTROLLER = {"gain": 1e6, "tau": THESIS_TIME_CONSTANT_S, "sample_period": 0.02, "control_modes": 5}


_require = ConfigError.require  # ConfigError naming key, value and the allowed range unless ok


@dataclass(frozen=True)
class UQConfig:
    """A validated study (module docstring); ``inputs`` {NAME: Distribution} in INPUTS order."""

    inputs: dict
    samples: int = 1000
    seed: int = 0
    method: str = "montecarlo"
    models: tuple = ("solid",)
    mesh: str = "coarse"
    n_modes: int = 10
    n_roots: int = 10
    alpha_deg: tuple = DEFAULT_ALPHA_DEG
    frequency_scale: float = 1.0
    attachment: dict = field(default_factory=lambda: {"kind": "base"})
    controller: dict | None = None  # NOMINAL_CONTROLLER keys; None: no control outputs

    @property
    def names(self) -> tuple:
        return tuple(self.inputs)

    @property
    def needs_fe(self) -> bool:
        """True when a sample needs its own cantilever solve (geometry, ν, the patch stiffness;
        E too under an elastic attachment, whose springs do not scale with E: fem.scaling)."""
        elastic = self.attachment["kind"] == "elastic"
        return any(INPUTS[n].needs_fe or (elastic and n.startswith("E")) for n in self.inputs)

    @property
    def n_evaluations(self) -> int:
        return self.samples * (len(self.inputs) + 2) if self.method == "sobol" else self.samples

    def nominal(self, name: str) -> float:
        """The value ``name`` takes when it is not uncertain (SI)."""
        t = preset("transmitter")
        values = {"E": t.youngs_modulus, "nu": t.poisson_ratio, "inner_radius": t.ri, "outer_radius": t.ro,
                  "length": t.length, "spacing": DEFAULT_CM_SPACING_M,
                  "attachment_stiffness": self.attachment.get("stiffness", math.nan),
                  **{f"rho_{b}": preset(b).density for b in BODIES},
                  **{f"E_{b}": preset(b).youngs_modulus for b in BODIES}}
        if name in ("gain", "tau"):
            return (self.controller or NOMINAL_CONTROLLER)[name]
        return values[name]

    def support(self, name: str) -> tuple:
        """(lowest, highest) value of ``name`` over the study: its distribution's support, or its
        nominal value twice."""
        return self.inputs[name].support if name in self.inputs else (self.nominal(name),) * 2


def _attachment(value) -> dict:
    _require(isinstance(value, dict), "attachment", value, "a table with kind = 'base' or 'elastic'")
    kind = value.get("kind", "base")
    _require(kind in ("base", "elastic"), "attachment.kind", kind, "'base' or 'elastic'")
    allowed = {"kind"} if kind == "base" else {"kind", "stiffness", *SIDE_KEYS}
    extra = sorted(set(value) - allowed)
    _require(not extra, f"attachment.{extra[0] if extra else ''}", value.get(extra[0]) if extra else None,
             f"keys {', '.join(sorted(allowed))} with kind = {kind!r}")
    if kind == "base":
        return {"kind": "base"}
    out = {"kind": "elastic", **DEFAULT_SIDE_PATCH}
    for k in SIDE_KEYS:
        if k in value:
            lo, hi = SIDE_RANGES[k]
            _require(_is_number(value[k]) and lo <= value[k] <= hi, f"attachment.{k}", value[k],
                     f"a number {lo:g}..{hi:g}")
            out[k] = float(value[k])
    lo, hi = STIFFNESS_RANGE
    k = value.get("stiffness")
    _require(_is_number(k) and lo <= k <= hi, "attachment.stiffness", k, f"a number {lo:g}..{hi:g} N/m³")
    out["stiffness"] = float(k)
    return out


def _controller(value, n_modes: int) -> dict:
    _require(isinstance(value, dict), "controller", value, f"a table with keys {', '.join(CONTROLLER_KEYS)}")
    extra = sorted(set(value) - set(CONTROLLER_KEYS))
    _require(not extra, f"controller.{extra[0] if extra else ''}", value.get(extra[0]) if extra else None,
             f"keys {', '.join(CONTROLLER_KEYS)}")
    out = {**NOMINAL_CONTROLLER, **value}
    for k, rng in CONTROLLER_KEYS.items():
        if rng is None:
            _require(_is_int(out[k]) and 1 <= out[k] <= n_modes, f"controller.{k}", out[k],
                     f"an integer 1..{n_modes} (n_modes)")
        else:
            _require(_is_number(out[k]) and rng[0] <= out[k] <= rng[1], f"controller.{k}", out[k],
                     f"a number {rng[0]:g}..{rng[1]:g} (SI)")
            out[k] = float(out[k])
    return out


def _inputs(value) -> dict:
    _require(isinstance(value, dict) and len(value) > 0, "inputs", value,
             f"a table of at least one [inputs.NAME], NAME one of {', '.join(INPUTS)}")
    unknown = sorted(set(value) - set(INPUTS))
    _require(not unknown, f"inputs.{unknown[0] if unknown else ''}", value.get(unknown[0]) if unknown else None,
             f"an input name, one of {', '.join(INPUTS)}")
    out = {}
    for name in INPUTS:  # INPUTS order: the column order of every table
        if name in value:
            d: Distribution = distribution_from_table(value[name], f"inputs.{name}")
            lo, hi = d.support
            r_lo, r_hi = INPUTS[name].range
            _require(r_lo <= lo and hi <= r_hi, f"inputs.{name}", f"{d.describe()}, support [{lo:g}, {hi:g}]",
                     f"a distribution whose support lies in [{r_lo:g}, {r_hi:g}] {INPUTS[name].unit} "
                     "(truncate it with low / high)")
            out[name] = d
    both = [n for n in ("E_transmitter", "E_receiver") if n in out]
    _require(not ("E" in out and both), f"inputs.{both[0] if both else ''}", "given with inputs.E",
             "either E (both bodies) or E_transmitter / E_receiver")
    return out


def _check_feasible(cfg: UQConfig) -> None:
    """Bounds that make some sample impossible, refused before any work."""
    ri, ro = cfg.support("inner_radius"), cfg.support("outer_radius")
    key = "inputs.inner_radius" if "inner_radius" in cfg.inputs else "inputs.outer_radius"
    _require(ri[1] < ro[0], key, f"R_i up to {ri[1]:g} m, R_o from {ro[0]:g} m",
             "R_i < R_o for every sample (the largest inner radius below the smallest outer radius)")
    spacing = cfg.support("spacing")
    _require(spacing[0] > 2 * ro[1], "inputs.spacing" if "spacing" in cfg.inputs else "inputs.outer_radius",
             f"spacing from {spacing[0]:g} m, R_o up to {ro[1]:g} m",
             "a CM spacing above the outer diameter 2 R_o for every sample (the receiver's sweep about t1 "
             "clears the transmitter)")
    if "attachment_stiffness" in cfg.inputs:
        _require(cfg.attachment["kind"] == "elastic", "inputs.attachment_stiffness", cfg.attachment["kind"],
                 "attachment.kind = 'elastic' (the stiffness of the elastic patch)")
    if cfg.attachment["kind"] == "elastic":
        _require("beam" not in cfg.models, "models", list(cfg.models),
                 "models with a wall (shell, solid) with attachment.kind = 'elastic'")
        z0, half = cfg.attachment["z_centre"], 0.5 * cfg.attachment["z_length"]
        length = cfg.support("length")
        _require(z0 - half < length[0] and z0 + half > 0.0, "attachment.z_centre", z0,
                 f"a patch overlapping every sample's wall, 0 < z < {length[0]:g} m (z_length = {2 * half:g} m)")
    limit = MAX_FE_EVALUATIONS if cfg.needs_fe else MAX_EVALUATIONS
    per = len(cfg.inputs) + 2 if cfg.method == "sobol" else 1
    _require(cfg.n_evaluations <= limit, "samples", cfg.samples,
             f"an integer 1..{limit // per} ({limit} evaluations{' of N(D + 2)' if per > 1 else ''}"
             f"{' with an FE solve each' if cfg.needs_fe else ''})")


def load_uq_config(path, samples: int | None = None, seed: int | None = None) -> UQConfig:
    """The validated study of the TOML ``path`` (module docstring); ``samples`` / ``seed``
    (the command line's --samples, --seed) override the file's."""
    return uq_config_from_table(read_toml(Path(path)), samples, seed)


def main_job_uq_config(table, where: str) -> UQConfig:
    """The validated study of the main job's ``[uq]`` table (the keys of a uq TOML, module
    docstring); a bad key raises ConfigError naming it as ``<where>.<key>`` (e.g.
    ``run.toml: uq.inputs.E``)."""
    _require(isinstance(table, dict), where, table, "a table with the keys of a uq study (brm/uq/config.py)")
    try:
        return uq_config_from_table(dict(table))
    except InputError as e:
        raise ConfigError(f"{where}.{e}") from None


def uq_config_from_table(data: dict, samples: int | None = None, seed: int | None = None) -> UQConfig:
    """The validated study of the TOML table ``data`` (:func:`load_uq_config`)."""
    unknown = sorted(set(data) - set(TOP_KEYS))
    _require(not unknown, unknown[0] if unknown else "", data.get(unknown[0]) if unknown else None,
             f"a top-level key, one of {', '.join(TOP_KEYS)}")
    _require("inputs" in data, "inputs", None, "at least one [inputs.NAME] table")
    values = {}
    if samples is not None:
        data["samples"] = samples
    if seed is not None:
        data["seed"] = seed
    if "samples" in data:
        _require(_is_int(data["samples"]) and data["samples"] >= 1, "samples", data["samples"], "an integer ≥ 1")
        values["samples"] = data["samples"]
    if "seed" in data:
        _require(_is_int(data["seed"]) and 0 <= data["seed"] < 2**32, "seed", data["seed"], "an integer 0..2³² − 1")
        values["seed"] = data["seed"]
    if "method" in data:
        _require(data["method"] in METHODS, "method", data["method"], f"one of {list(METHODS)}")
        values["method"] = data["method"]
    if values.get("method") == "sobol":
        n = values.get("samples", UQConfig.samples)
        _require(n >= 2 and n & (n - 1) == 0, "samples", n,
                 "a power of 2 ≥ 2 with method = 'sobol' (the Sobol sequence's balance)")
    if "models" in data:
        values["models"] = parse_models(data["models"], "models")
    if "mesh" in data:
        _require(data["mesh"] in MESH_LEVELS, "mesh", data["mesh"], f"one of {list(MESH_LEVELS)}")
        values["mesh"] = data["mesh"]
    lo, hi = N_MODES_RANGE
    n_modes = data.get("n_modes", UQConfig.n_modes)
    _require(_is_int(n_modes) and lo <= n_modes <= min(hi, MAX_MODES // 2), "n_modes", n_modes,
             f"an integer {lo}..{min(hi, MAX_MODES // 2)}")
    values["n_modes"] = n_modes
    n_roots = data.get("n_roots", min(UQConfig.n_roots, 2 * n_modes))
    _require(_is_int(n_roots) and 1 <= n_roots <= 2 * n_modes, "n_roots", n_roots, f"an integer 1..{2 * n_modes} (2 n_modes)")
    values["n_roots"] = n_roots
    if "alpha_deg" in data:
        a = data["alpha_deg"]
        _require(isinstance(a, list) and 1 <= len(a) <= MAX_ANGLES and all(_is_number(x) and 0 <= x <= 180 for x in a)
                 and len(set(a)) == len(a), "alpha_deg", a,
                 f"a list of 1..{MAX_ANGLES} distinct angles 0 <= α <= 180 (deg)")
        values["alpha_deg"] = tuple(float(x) for x in a)
    if "frequency_scale" in data:
        v = data["frequency_scale"]
        _require(frequency_scale_ok(v), "frequency_scale", v, FREQUENCY_SCALE_ALLOWED)
        values["frequency_scale"] = float(v)
    if "attachment" in data:
        values["attachment"] = _attachment(data["attachment"])
    inputs = _inputs(data["inputs"])
    if "controller" in data or {"gain", "tau"} & set(inputs):
        values["controller"] = _controller(data.get("controller", {}), n_modes)
    cfg = UQConfig(inputs=inputs, **values)
    _check_feasible(cfg)
    return cfg
