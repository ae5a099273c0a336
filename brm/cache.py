"""The study cache of the main job: each study's result (brm.pipeline.STUDIES) under ``OUT/.cache/``,
keyed by the digest of everything it is computed from, so a rerun with unchanged inputs reuses it.

The key (:func:`study_key`) is the SHA-256 of: the study's name; the code version (the bytes of
every source file of the project's packages, :func:`code_version`); the run's configuration
(every field of ``RunConfig`` but the output directory and the display options, plus the bytes
of a layout file it names; the ``[uq]`` table keys the uq study only); the ``content_sha256`` of every modal set the run wrote; and the
factorization method the FE solves use. Any change of any of these makes another key.

One entry per study, ``OUT/.cache/<study>.npz``, replaced whole (brm_kernel.atomic): a JSON
manifest of the result's structure, its arrays, the key it was computed under and a SHA-256 of
manifest and arrays together. It is read with ``allow_pickle=False`` and rebuilt only from plain
data: numbers, strings, arrays, tuples, lists, dicts, pandas tables, and dataclasses and enums
defined in the project's own packages (no other class is ever imported or called); a dataclass
field marked ``metadata={"transient": True}`` (live solver objects) is not stored and comes back
as its default. An entry
under another key (foreign), whose digest does not match (edited) or that cannot be read
(truncated, not an archive) is recomputed, never trusted, and the report says which.
A result holding anything else (e.g. a function) is not cached: the study then runs every time.
"""

import dataclasses
import enum
import hashlib
import importlib
import io
import json
from pathlib import Path

import numpy as np
import pandas as pd

from brm_kernel.atomic import replace_file

CODE_PACKAGES = ("brm", "brm_kernel", "fem", "modal_data", "brm_dyn")
PROJECT_MODULES = tuple(f"{p}." for p in CODE_PACKAGES) + CODE_PACKAGES
CACHE_DIR = ".cache"
_NOT_KEYED = ("out", "quiet", "skip", "use_cache")  # RunConfig fields that do not change a study's result
_OWN_FIELDS = {"uq": "uq"}  # RunConfig fields that key only the study of that name (the [uq] table: the uq stage)


class Uncacheable(TypeError):
    """A result holds a value the cache does not store (it is then recomputed on every run)."""


def code_version() -> str:
    """SHA-256 over the path and bytes of every ``.py`` and ``.toml`` file of the project's packages."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for package in CODE_PACKAGES:
        for path in sorted((root / package).rglob("*")):
            if path.suffix in (".py", ".toml") and path.is_file():
                h.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def _config_fields(cfg, study: str) -> dict:
    fields = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)
              if f.name not in _NOT_KEYED and _OWN_FIELDS.get(f.name, study) == study}
    if fields.get("layout") is not None:
        fields["layout_bytes_sha256"] = hashlib.sha256(Path(fields["layout"]).read_bytes()).hexdigest()
    return fields


def study_key(study: str, cfg, set_digests: dict, method: str, code: str) -> str:
    """The cache key of ``study`` (module doc). ``set_digests``: {set name: content_sha256};
    ``method``: the factorization method; ``code``: :func:`code_version`."""
    doc = {"study": study, "code": code, "config": _config_fields(cfg, study), "sets": dict(sorted(set_digests.items())),
           "factorization": method}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


# ---------------------------------------------------------------------------------- codec

def _class_path(cls) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def _project_class(path: str):
    module, _, name = path.partition(":")
    if not module.startswith(PROJECT_MODULES):
        raise ValueError(f"class {path!r} is not one of the project's")
    obj = importlib.import_module(module)
    for part in name.split("."):
        obj = getattr(obj, part)
    if not isinstance(obj, type):
        raise ValueError(f"{path!r} is not a class")
    return obj


class _Encoder:
    def __init__(self):
        self.arrays = []

    def array(self, a: np.ndarray) -> dict:
        if a.dtype.kind == "O":
            return {"t": "objarray", "shape": list(a.shape), "v": [self(v) for v in a.ravel().tolist()]}
        self.arrays.append(np.ascontiguousarray(a))
        return {"t": "array", "k": len(self.arrays) - 1}

    def __call__(self, v):
        if v is None or isinstance(v, (bool, str)):
            return {"t": "plain", "v": v}
        if isinstance(v, enum.Enum):
            return {"t": "enum", "cls": _class_path(type(v)), "v": self(v.value)}
        if type(v) in (int, float):
            return {"t": type(v).__name__, "v": repr(v)}
        if isinstance(v, np.generic):
            return {"t": "npscalar", "dtype": v.dtype.str, "v": self.array(np.asarray(v).reshape(1))}
        if isinstance(v, np.ndarray):
            return self.array(v)
        if isinstance(v, (tuple, list)):
            return {"t": type(v).__name__, "v": [self(x) for x in v]}
        if isinstance(v, dict):
            return {"t": "dict", "k": [self(k) for k in v], "v": [self(x) for x in v.values()]}
        if isinstance(v, pd.DataFrame):
            return {"t": "frame", "columns": [self(c) for c in v.columns], "index": self(v.index.to_numpy()),
                    "data": [self(v[c].to_numpy()) for c in v.columns]}
        if dataclasses.is_dataclass(v) and not isinstance(v, type) and type(v).__module__.startswith(PROJECT_MODULES):
            return {"t": "dataclass", "cls": _class_path(type(v)),
                    "v": {f.name: self(getattr(v, f.name)) for f in dataclasses.fields(v)
                          if f.init and not f.metadata.get("transient")}}
        raise Uncacheable(f"a {type(v).__name__} is not stored by the study cache")


def without_transient(value):
    """``value`` with the transient fields of a dataclass (``metadata={"transient": True}``: live
    solver objects) at their defaults, as the cache stores it; itself if it has none. For a
    result that crosses to another process."""
    if not dataclasses.is_dataclass(value) or isinstance(value, type):
        return value
    drop = {f.name: f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
            for f in dataclasses.fields(value) if f.metadata.get("transient")}
    return dataclasses.replace(value, **drop) if drop else value


def _decode(node, arrays):
    t, v = node["t"], node.get("v")
    if t == "plain":
        return v
    if t in ("int", "float"):
        return int(v) if t == "int" else float(v)
    if t == "array":
        return arrays[node["k"]]
    if t == "objarray":
        out = np.empty(len(v), dtype=object)
        out[:] = [_decode(x, arrays) for x in v]
        return out.reshape(node["shape"])
    if t == "npscalar":
        return _decode(v, arrays).astype(np.dtype(node["dtype"]))[0]
    if t in ("tuple", "list"):
        items = [_decode(x, arrays) for x in v]
        return tuple(items) if t == "tuple" else items
    if t == "dict":
        return {_decode(k, arrays): _decode(x, arrays) for k, x in zip(node["k"], v)}
    if t == "frame":
        columns = [_decode(c, arrays) for c in node["columns"]]
        data = {c: _decode(d, arrays) for c, d in zip(columns, node["data"])}
        return pd.DataFrame(data, columns=columns, index=_decode(node["index"], arrays))
    if t == "enum":
        return _project_class(node["cls"])(_decode(v, arrays))
    if t == "dataclass":
        cls = _project_class(node["cls"])
        if not dataclasses.is_dataclass(cls):
            raise ValueError(f"{node['cls']!r} is not a dataclass")
        return cls(**{name: _decode(x, arrays) for name, x in v.items()})
    raise ValueError(f"unknown node type {t!r}")


def _digest(manifest: str, arrays: list) -> str:
    h = hashlib.sha256(manifest.encode())
    for a in arrays:
        h.update(a.dtype.str.encode() + repr(a.shape).encode() + a.tobytes())
    return h.hexdigest()


class StudyCache:
    """The cache of one output directory (``OUT/.cache``); ``enabled=False`` (``--no-cache``)
    reads nothing and writes nothing. ``notes`` collects, per study, what happened to it
    ("reused", or "recomputed: <why>") for the report."""

    def __init__(self, out: Path, enabled: bool = True):
        self.directory, self.enabled, self.notes = Path(out) / CACHE_DIR, enabled, {}

    def _path(self, study: str) -> Path:
        return self.directory / f"{study}.npz"

    def load(self, study: str, key: str):
        """(True, value) for an entry of ``study`` computed under ``key``; (False, None) otherwise,
        with the reason in ``notes``."""
        if not self.enabled:
            return False, None
        path = self._path(study)
        if not path.exists():
            return False, None
        try:
            with np.load(path, allow_pickle=False) as z:
                manifest, stored_key, digest = str(z["manifest"]), str(z["key"]), str(z["digest"])
                arrays = [z[f"a{i}"] for i in range(len(z.files) - 3)]
            if stored_key != key:
                self.notes[study] = "recomputed: the cache entry was computed from other inputs"
                return False, None
            if _digest(manifest, arrays) != digest:
                self.notes[study] = "recomputed: the cache entry's digest does not match its content (edited)"
                return False, None
            value = _decode(json.loads(manifest), arrays)
        except Exception as e:  # a truncated or foreign file is recomputed, never trusted
            self.notes[study] = f"recomputed: the cache entry could not be read ({type(e).__name__})"
            return False, None
        self.notes[study] = "reused (inputs unchanged)"
        return True, value

    def store(self, study: str, key: str, value) -> None:
        """Write ``value`` as the entry of ``study`` under ``key`` (nothing when disabled or when the
        value is not storable)."""
        if not self.enabled:
            return
        enc = _Encoder()
        try:
            manifest = json.dumps(enc(value))
        except Uncacheable as e:
            self.notes.setdefault(study, f"not cached: {e}")
            return
        buf = io.BytesIO()
        np.savez(buf, manifest=np.array(manifest), key=np.array(key), digest=np.array(_digest(manifest, enc.arrays)),
                 **{f"a{i}": a for i, a in enumerate(enc.arrays)})
        self.directory.mkdir(exist_ok=True)
        replace_file(self._path(study), buf.getvalue())
