"""Readers that no file can crash: JSON and npz parsed under stated limits, every violation a
:class:`SafeReadError` (a ``ValueError``) with a one-line reason, before anything large is
allocated.

JSON (:func:`parse_json`): at most ``MAX_JSON_BYTES``, nesting at most ``MAX_JSON_DEPTH``
(checked on the bytes before the parser recurses), integers of at most ``MAX_INT_DIGITS``
digits (a float conversion cannot overflow), duplicate keys refused (the second value would
silently win), strict UTF-8.

npz (:func:`npz_arrays`): at most ``MAX_NPZ_BYTES`` on disk; every member a ``.npy`` whose
header (shape, dtype) is read and checked first: no object dtype, the data size the header
claims equal to the member's stored size, every member and the total at most
``MAX_ARRAY_BYTES`` uncompressed, a compressed member at most ``MAX_COMPRESSION_RATIO`` times
its compressed size (a zip bomb is refused before it is inflated).

TOML (:func:`read_toml`, the config and the layout): at most ``MAX_TOML_BYTES`` (checked on
the file's size before it is read), strict UTF-8, nesting the parser can follow (a file nested
tens of thousands deep is refused, not a RecursionError).
"""

import io
import json
import re
import tomllib
import zipfile
from pathlib import Path

import numpy as np

MAX_JSON_BYTES = 256 * 2**20  # a 50-mode set is ~0.1 MB; headroom for any mesh metadata
MAX_JSON_DEPTH = 32  # the modal set nests 4 deep
MAX_INT_DIGITS = 19  # |int| < 10^19: counts and indices (int64)
MAX_NPZ_BYTES = 8 * 2**30  # a 1e6-node, 50-mode solid holds ~1.3 GB of shapes
MAX_ARRAY_BYTES = 8 * 2**30
MAX_COMPRESSION_RATIO = 200  # float arrays deflate ~1.1-5:1, all-zero ones up to ~1030:1
MAX_TOML_BYTES = 2**20  # a config or layout is a few hundred bytes

_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"', re.DOTALL)
_BRACKET = re.compile(rb"[\[\]{}]")


class SafeReadError(ValueError):
    """A file outside the reader's limits or malformed; the message is the reason."""


def _depth(data: bytes) -> int:
    depth = deepest = 0
    for m in _BRACKET.finditer(_STRING.sub(b'""', data)):
        depth += 1 if m.group() in (b"[", b"{") else -1
        deepest = max(deepest, depth)
    return deepest


def _no_duplicates(pairs):
    out = {}
    for k, v in pairs:
        if k in out:
            raise SafeReadError(f"duplicate key {k!r} in one object (a reader would silently keep the last)")
        out[k] = v
    return out


def _int(text: str) -> int:
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        raise SafeReadError(f"integer of {len(text.lstrip('-'))} digits; at most {MAX_INT_DIGITS} allowed")
    return int(text)


def parse_json(data: bytes):
    """The JSON value of ``data`` (bytes, UTF-8) within the module's limits; SafeReadError otherwise."""
    if len(data) > MAX_JSON_BYTES:
        raise SafeReadError(f"{len(data)} bytes; at most {MAX_JSON_BYTES} allowed")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise SafeReadError(f"not UTF-8 ({e})") from None
    depth = _depth(data)
    if depth > MAX_JSON_DEPTH:
        raise SafeReadError(f"nested {depth} deep; at most {MAX_JSON_DEPTH} allowed")
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates, parse_int=_int)
    except json.JSONDecodeError as e:
        raise SafeReadError(f"not valid JSON ({e})") from None
    except RecursionError:  # the depth scan above should make this unreachable
        raise SafeReadError("nested too deep") from None


def _member_header(zf: zipfile.ZipFile, info: zipfile.ZipInfo):
    """(shape, dtype) of the .npy member ``info``, checked against its stored size."""
    with zf.open(info) as f:
        try:
            version = np.lib.format.read_magic(f)
            if version == (1, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
            elif version in ((2, 0), (3, 0)):
                shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
            else:
                raise SafeReadError(f"{info.filename}: .npy format version {version} is not supported")
        except (ValueError, EOFError, SyntaxError) as e:
            raise SafeReadError(f"{info.filename}: not a readable .npy header ({e})") from None
        header_end = f.tell()
    if dtype.hasobject:
        raise SafeReadError(f"{info.filename}: dtype {dtype} holds Python objects, which cannot be read "
                            "without pickle (refused)")
    if any(not isinstance(s, int) or s < 0 for s in shape):
        raise SafeReadError(f"{info.filename}: shape {shape} is not a tuple of counts")
    n_bytes = int(np.prod(shape, dtype=object)) * dtype.itemsize
    if n_bytes > MAX_ARRAY_BYTES:
        raise SafeReadError(f"{info.filename}: header claims shape {shape} ({n_bytes} bytes); at most "
                            f"{MAX_ARRAY_BYTES} allowed")
    if header_end + n_bytes != info.file_size:
        raise SafeReadError(f"{info.filename}: header claims shape {shape} of {dtype} ({n_bytes} bytes) but the "
                            f"member holds {info.file_size - header_end} bytes of data")
    return shape, dtype


def npz_arrays(data: bytes) -> dict:
    """{name: array} of the npz ``data`` within the module's limits; SafeReadError otherwise."""
    if len(data) > MAX_NPZ_BYTES:
        raise SafeReadError(f"{len(data)} bytes; at most {MAX_NPZ_BYTES} allowed")
    try:
        zf = zipfile.ZipFile(io.BytesIO(data))
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as e:
        raise SafeReadError(f"not a readable npz archive ({e})") from None
    with zf:
        infos = zf.infolist()
        total = 0
        for info in infos:
            if not info.filename.endswith(".npy") or "/" in info.filename:
                raise SafeReadError(f"member {info.filename!r} is not a top-level .npy array")
            if info.compress_type != zipfile.ZIP_STORED and \
                    info.file_size > MAX_COMPRESSION_RATIO * max(info.compress_size, 1):
                raise SafeReadError(f"member {info.filename!r} inflates {info.compress_size} to {info.file_size} "
                                    f"bytes, more than {MAX_COMPRESSION_RATIO}:1 (a zip bomb?)")
            total += info.file_size
        if total > MAX_ARRAY_BYTES:
            raise SafeReadError(f"members total {total} bytes uncompressed; at most {MAX_ARRAY_BYTES} allowed")
        names = [info.filename[:-len(".npy")] for info in infos]
        if len(set(names)) != len(names):
            raise SafeReadError(f"duplicate members in {sorted(names)}")
        out = {}
        try:
            for name, info in zip(names, infos):
                _member_header(zf, info)
                with zf.open(info) as f:
                    out[name] = np.lib.format.read_array(f, allow_pickle=False)
        except (zipfile.BadZipFile, OSError, EOFError, ValueError) as e:
            if isinstance(e, SafeReadError):
                raise
            raise SafeReadError(f"not a readable npz archive ({e})") from None
    return out


def read_toml(path) -> dict:
    """The TOML file ``path`` parsed under the limits of the module doc; SafeReadError (the
    reason) for a file too large, not UTF-8, nested too deep or not valid TOML. OSError passes."""
    path = Path(path)
    size = path.stat().st_size
    if size > MAX_TOML_BYTES:
        raise SafeReadError(f"{size} bytes; at most {MAX_TOML_BYTES} allowed")
    try:
        return tomllib.loads(path.read_bytes().decode("utf-8"))
    except UnicodeDecodeError as e:
        raise SafeReadError(f"not UTF-8 text ({e})") from None
    except tomllib.TOMLDecodeError as e:
        raise SafeReadError(f"not valid TOML ({e})") from None
    except RecursionError:
        raise SafeReadError("nested deeper than the TOML parser follows; a config or layout nests 3 deep") from None
