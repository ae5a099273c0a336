"""Run configuration of the main job: documented defaults, a TOML file, command-line overrides.

Precedence: command line > ``--config`` TOML > defaults below. Every bad value raises
:class:`ConfigError` naming the option or config key, the value and the allowed range; the
pipeline turns it into exit code 2 and a one-line message.

TOML keys (all optional)::

    models = ["beam", "shell", "solid"]  # element families of fem.model.FAMILIES (default: all of them)
    mesh = "default"                 # coarse | default | fine
    n_modes = 20                     # 5..50 (Figure 14 / 17 compare five modes); 20 puts the first
                                     # 12 free-free roots of the default solid within 0.5 % (truth.py)
    alpha_points = 181               # gimbal angles on [0, π], 2..3601 (0.05° steps)
    frequency_scale = 1.0            # the thesis's flexibility factor (it used 0.1), 1e-3..1e3
    layout = "my_layout.toml"        # brm_dyn layout, relative to this file
    truth_models = ["shell", "solid"]  # models also solved free-free as one FE model ([] or --no-truth: none)
    truth_angles_deg = [0.0, 45.0, 90.0, 180.0]  # gimbal angles of that full model, 0..180 deg
    [attachment]                     # kind = "base" (default) or "side" + the SidePatch fields
    kind = "side"
    z_centre = 2.0                   # m
    z_length = 1.0                   # m
    angular_width_deg = 90.0
    azimuth_deg = 0.0
    [bodies.transmitter]             # overrides of the Figure 11 parameters (SI), ranges in BODY_RANGES
    density = 233.23
    [meshes.solid]                   # explicit division counts instead of the named level
    n_theta = 32                     # the run's models at most MAX_DOF DOF each
    [uq]                             # an uncertainty study run as the main job's stage "uq": the keys
    samples = 500                    # of a `python -m brm uq` TOML (brm/uq/config.py), its own
    [uq.inputs.E]                    # models, mesh and nominal values (Figure 11, not [bodies])
    distribution = "lognormal"
    median = 1e8
    sigma_ln = 0.1

Every size and value is checked here, before the FE stage starts (keys of models not run too):
the message names the key, the value and the allowed range, and for mesh sizes the DOF count
and a memory estimate.
"""

from dataclasses import dataclass, field
from pathlib import Path

from fem.body import preset
from fem.model import family_names, mesh_counts, model_size, usable_memory_bytes
from brm_dyn.freefree.eigen import MAX_ALPHA_POINTS
from brm_kernel.errors import InputError
from brm_kernel.safe_read import SafeReadError, read_toml as safe_read_toml
from modal_data.modal_set import FREQUENCY_SCALE_ALLOWED, frequency_scale_ok

MESH_LEVELS = ("coarse", "default", "fine")
BODY_KEYS = ("inner_diameter", "outer_diameter", "length", "youngs_modulus", "poisson_ratio", "density")
SIDE_KEYS = ("z_centre", "z_length", "angular_width_deg", "azimuth_deg")
# The default side patch: centred on the wall's mid-length, facing +t1 (towards the gimbal
# of the transmitter in the default layout), 1 m long and a quarter of the circumference.
DEFAULT_SIDE_PATCH = {"z_centre": 2.0, "z_length": 1.0, "angular_width_deg": 90.0, "azimuth_deg": 0.0}
N_MODES_RANGE = (5, 50)
ALPHA_POINTS_RANGE = (2, MAX_ALPHA_POINTS)  # the report's curves over α need two angles
# Ranges a structural engineer accepts for a telescope tube (SI): from a thin film to a
# building, from foams to tungsten, from rubber-like to diamond stiffness.
BODY_RANGES = {
    "inner_diameter": (0.0, 100.0),  # m (0 = solid rod)
    "outer_diameter": (1e-3, 100.0),  # m
    "length": (1e-2, 1000.0),  # m
    "youngs_modulus": (1e6, 1.5e12),  # Pa
    "poisson_ratio": (0.0, 0.49),  # 1
    "density": (1.0, 25000.0),  # kg/m³
}
SIDE_RANGES = {"z_centre": (0.0, 1000.0), "z_length": (1e-3, 1000.0), "angular_width_deg": (1.0, 360.0),
               "azimuth_deg": (-360.0, 360.0)}
MAX_DOF = 2_000_000  # per body model (the solver bench reaches 1e5 on 2 cores)
TOP_KEYS = ("models", "mesh", "n_modes", "alpha_points", "frequency_scale", "layout", "attachment",
            "bodies", "meshes", "truth_models", "truth_angles_deg", "uq")


class ConfigError(InputError):
    """Bad option or config key: the message names it, the value and the allowed range."""


_require = ConfigError.require  # raise ConfigError naming key, value and the allowed range unless ok


@dataclass(frozen=True)
class RunConfig:
    """Everything the main job needs; SI units."""

    out: Path = Path("out")
    models: tuple = field(default_factory=family_names)  # element families, registration order
    mesh: str = "default"
    n_modes: int = 20
    attachment: dict = field(default_factory=lambda: {"kind": "base"})
    alpha_points: int = 181
    frequency_scale: float = 1.0
    layout: Path | None = None
    bodies: dict = field(default_factory=dict)  # body -> {parameter: value} overrides
    meshes: dict = field(default_factory=dict)  # model -> explicit counts
    quiet: bool = False
    truth_models: tuple = ("shell", "solid")  # of those in models; the others get the n vs 2n estimate only
    truth_angles_deg: tuple = (0.0, 45.0, 90.0, 180.0)
    skip: tuple = ()  # studies left out (--skip/--only; names in brm.pipeline.STUDIES)
    use_cache: bool = True  # reuse a study's result from OUT/.cache when its inputs are unchanged (brm.cache)
    uq: object = None  # the [uq] table's study (brm.uq.config.UQConfig), or None: no uq stage


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def parse_models(value, key: str = "--models") -> tuple:
    """The element families named in ``value`` (comma-separated text or a TOML list), in
    registration order (fem.model.FAMILIES); anything else raises ConfigError naming ``key``."""
    models = family_names()
    _require(isinstance(value, (str, list)), key, value, f"a list of models from {list(models)}")
    names = [m.strip() for m in value.split(",")] if isinstance(value, str) else value
    _require(len(names) > 0 and all(m in models for m in names) and len(set(names)) == len(names),
             key, value, f"a non-empty list of distinct models from {list(models)}")
    return tuple(m for m in models if m in names)


def _attachment(value, key: str) -> dict:
    if isinstance(value, str):
        _require(value in ("base", "side"), key, value, "'base' or 'side'")
        return {"kind": "base"} if value == "base" else {"kind": "side", **DEFAULT_SIDE_PATCH}
    _require(isinstance(value, dict), key, value, "'base', 'side' or a table")
    kind = value.get("kind", "base")
    _require(kind in ("base", "side"), f"{key}.kind", kind, "'base' or 'side'")
    extra = set(value) - {"kind", *SIDE_KEYS}
    bad = sorted(extra)[0] if extra else ""
    _require(not extra, f"{key}.{bad}", value.get(bad), f"keys kind, {', '.join(SIDE_KEYS)}")
    if kind == "base":
        _require(set(value) <= {"kind"}, key, value, "no patch fields with kind = 'base'")
        return {"kind": "base"}
    out = {"kind": "side", **DEFAULT_SIDE_PATCH}
    for k in SIDE_KEYS:
        if k in value:
            lo, hi = SIDE_RANGES[k]
            _require(_is_number(value[k]) and lo <= value[k] <= hi, f"{key}.{k}", value[k], f"a number {lo:g}..{hi:g}")
            out[k] = float(value[k])
    return out


def read_toml(path: Path, option: str = "--config") -> dict:
    """The TOML file ``path`` as a dict; ConfigError naming ``option`` if it is missing, not
    UTF-8 or not TOML."""
    _require(path.is_file(), option, str(path), "an existing TOML file")
    try:
        return safe_read_toml(path)
    except SafeReadError as e:
        raise ConfigError(f"{option} {path}: {e}; allowed: a UTF-8 TOML file") from None


def _from_toml(path: Path) -> dict:
    data = read_toml(path)
    unknown = sorted(set(data) - set(TOP_KEYS))
    bad = unknown[0] if unknown else ""
    _require(not unknown, f"{path.name}: {bad}", data.get(bad), f"keys {', '.join(TOP_KEYS)}")
    out = {}
    if "models" in data:
        out["models"] = parse_models(data["models"], f"{path.name}: models")
    for key, check, allowed in (("mesh", lambda v: v in MESH_LEVELS, f"one of {list(MESH_LEVELS)}"),
                                ("n_modes", _is_int, "an integer"),
                                ("alpha_points", _is_int, "an integer"),
                                ("frequency_scale", _is_number, "a number")):
        if key in data:
            _require(check(data[key]), f"{path.name}: {key}", data[key], allowed)
            out[key] = data[key]
    if "layout" in data:
        _require(isinstance(data["layout"], str), f"{path.name}: layout", data["layout"], "a file path")
        lay = (path.parent / data["layout"]).resolve()
        _require(lay.is_file(), f"{path.name}: layout", data["layout"], "an existing layout TOML file")
        out["layout"] = lay
    if "attachment" in data:
        out["attachment"] = _attachment(data["attachment"], f"{path.name}: attachment")
    if "truth_models" in data:
        v, models = data["truth_models"], family_names()
        _require(isinstance(v, list) and all(m in models for m in v), f"{path.name}: truth_models", v,
                 f"a list of models from {list(models)}")
        out["truth_models"] = tuple(m for m in models if m in v)
    if "truth_angles_deg" in data:
        v = data["truth_angles_deg"]
        _require(isinstance(v, list) and len(v) >= 1 and all(_is_number(a) and 0.0 <= a <= 180.0 for a in v),
                 f"{path.name}: truth_angles_deg", v, "a non-empty list of angles 0 <= α <= 180 (deg)")
        out["truth_angles_deg"] = tuple(float(a) for a in v)
    if "uq" in data:
        from brm.uq.config import main_job_uq_config  # brm.uq builds on this module

        out["uq"] = main_job_uq_config(data["uq"], f"{path.name}: uq")
    for table, allowed_keys in (("bodies", BODY_KEYS), ("meshes", None)):
        if table not in data:
            continue
        t = data[table]
        _require(isinstance(t, dict), f"{path.name}: {table}", t, "a table")
        names = ("transmitter", "receiver") if table == "bodies" else family_names()
        for name, params in t.items():
            _require(name in names and isinstance(params, dict), f"{path.name}: {table}.{name}", params,
                     f"a table named one of {list(names)}")
            keys = allowed_keys or tuple(mesh_counts(name, "default"))  # checked for every model, run or not
            for k, v in params.items():
                where = f"{path.name}: {table}.{name}.{k}"
                _require(k in keys, where, v, f"a key one of {list(keys)}")
                if allowed_keys:
                    lo, hi = BODY_RANGES[k]
                    _require(_is_number(v) and lo <= v <= hi, where, v, f"a number {lo:g}..{hi:g} (SI)")
                else:
                    _require(_is_int(v) and 1 <= v <= MAX_DOF, where, v, f"an integer count 1..{MAX_DOF}")
        out[table] = {name: dict(p) for name, p in t.items()}
    return out


def load_config(args) -> RunConfig:
    """The run's configuration: defaults < the ``--config`` TOML < the command line.

    Parameters
    ----------
    args : the argparse namespace of pipeline.py (``out``, ``config``, ``models``, ``mesh``,
        ``n_modes``, ``attachment``, ``alpha_points``, ``frequency_scale``, ``quiet``).

    Returns
    -------
    RunConfig, validated (SI units). A bad value raises ConfigError naming where it came from
    (the option, or the file and key), the value and the allowed range."""
    values = _from_toml(Path(args.config)) if args.config else {}
    origin = {k: f"{Path(args.config).name}: {k}" for k in values}
    if args.models is not None:
        values["models"] = parse_models(args.models)
    for key in ("mesh", "n_modes", "alpha_points", "frequency_scale"):
        if getattr(args, key) is not None:
            values[key] = getattr(args, key)
            origin[key] = "--" + key.replace("_", "-")
    if args.attachment is not None:
        values["attachment"] = _attachment(args.attachment, "--attachment")
    if getattr(args, "no_truth", False):
        values["truth_models"] = ()
    if "frequency_scale" in values and _is_number(values["frequency_scale"]):
        values["frequency_scale"] = float(values["frequency_scale"])
    _require(bool(args.out) and bool(str(args.out).strip()), "--out", args.out, "a non-empty directory path")
    cfg = RunConfig(out=Path(args.out), quiet=bool(args.quiet), **values)

    def name(key):
        return origin.get(key, "--" + key.replace("_", "-"))

    _require(cfg.mesh in MESH_LEVELS, name("mesh"), cfg.mesh, f"one of {list(MESH_LEVELS)}")
    lo, hi = N_MODES_RANGE
    _require(_is_int(cfg.n_modes) and lo <= cfg.n_modes <= hi, name("n_modes"), cfg.n_modes,
             f"an integer {lo} <= N <= {hi} (five modes are compared with Figures 14 and 17)")
    lo, hi = ALPHA_POINTS_RANGE
    _require(_is_int(cfg.alpha_points) and lo <= cfg.alpha_points <= hi, name("alpha_points"), cfg.alpha_points,
             f"an integer {lo}..{hi}")
    _require(frequency_scale_ok(cfg.frequency_scale), name("frequency_scale"), cfg.frequency_scale,
             FREQUENCY_SCALE_ALLOWED)
    if cfg.attachment["kind"] == "side":
        z0, half = cfg.attachment["z_centre"], 0.5 * cfg.attachment["z_length"]
        for body in ("transmitter", "receiver"):
            length = cfg.bodies.get(body, {}).get("length", preset(body).length)
            _require(z0 - half < length and z0 + half > 0.0, name("attachment") + ".z_centre", z0,
                     f"a patch overlapping the {body}'s wall, 0 < z < {length:g} m (z_length = {2 * half:g} m)")
    for m in cfg.models:
        n_dof, n_bytes = model_size(m, cfg.mesh, **cfg.meshes.get(m, {}))
        counts = {**mesh_counts(m, cfg.mesh), **cfg.meshes.get(m, {})}
        _require(n_dof <= MAX_DOF, f"meshes.{m}" if m in cfg.meshes else name("mesh"), counts,
                 f"at most {MAX_DOF} DOF per body model; these counts give {n_dof} DOF, roughly "
                 f"{n_bytes / 2**30:.3g} GiB for K, M and the factor")
        usable = usable_memory_bytes()
        _require(usable is None or n_bytes <= usable, f"meshes.{m}" if m in cfg.meshes else name("mesh"), counts,
                 f"a model within this machine's memory ({(usable or 0) / 2**30:.3g} GiB: physical memory or the "
                 f"address-space limit); these counts need roughly {n_bytes / 2**30:.3g} GiB for K, M and the factor")
    return cfg
