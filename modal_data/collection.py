"""A collection: one JSON naming several modal sets that belong together, with their checksums.

The thesis's numbers are one such collection (``thesis.json``): five modes per body, the
transmitter's and the receiver's sets, sharing the Figure 14 coupling. Each member is an
ordinary modal set beside the collection file; the collection stores the SHA-256 of each
member's JSON, so a reader notices a member replaced or edited after the collection was written.
"""

from pathlib import Path

from brm_kernel.atomic import replace_file
from brm_kernel.errors import ModalDataError
from modal_data.io import _json_bytes, read_modal_set, write_modal_set
from brm_kernel.safe_read import SafeReadError, parse_json
from modal_data.validate import sha256

COLLECTION_SCHEMA = {"name": "brm.modal_collection", "version": 1}


def write_collection(path, description: str, sets: dict) -> Path:
    """Write every set of ``sets`` ({label: ModalSet}) beside ``path`` and then the collection
    JSON ``path`` itself (atomically, last: the collection exists only once its members do)."""
    path = Path(path)
    if path.suffix != ".json" or not path.parent.is_dir():
        raise ModalDataError("path", f"{str(path)!r} is not allowed; allowed: <existing dir>/<name>.json")
    members = {}
    for label, s in sets.items():
        member = write_modal_set(path.parent, s)
        members[label] = {"file": member.name, "sha256": sha256(member.read_bytes())}
    doc = {"schema": COLLECTION_SCHEMA, "name": path.stem, "description": description, "sets": members}
    replace_file(path, _json_bytes(doc))
    return path


def read_collection(path) -> dict:
    """{label: ModalSet} of a collection; refuses (ModalDataError naming file, key, reason) an
    unknown schema, a missing member or a member whose checksum does not match."""
    path = Path(path)
    if not path.is_file():
        raise ModalDataError("path", "does not exist", file=path)
    try:
        doc = parse_json(path.read_bytes())
    except SafeReadError as e:
        raise ModalDataError("<document>", str(e), file=path) from None
    if not isinstance(doc, dict):
        raise ModalDataError("<root>", f"is {type(doc).__name__}; expected a JSON object", file=path)
    if doc.get("schema") != COLLECTION_SCHEMA:
        raise ModalDataError("schema", f"{doc.get('schema')!r} is not {COLLECTION_SCHEMA}", file=path)
    if not isinstance(doc.get("sets"), dict) or not doc["sets"]:
        raise ModalDataError("sets", "missing or empty", file=path)
    out = {}
    for label, m in doc["sets"].items():
        if not (isinstance(m, dict) and isinstance(m.get("file"), str) and "/" not in m["file"]):
            raise ModalDataError(f"sets.{label}", f"is {m!r}; expected {{file: <name>.json beside it, sha256}}",
                                 file=path)
        member = path.parent / m["file"]
        if not member.is_file():
            raise ModalDataError(f"sets.{label}.file", f"{member.name} does not exist", file=path)
        if sha256(member.read_bytes()) != m.get("sha256"):
            raise ModalDataError(f"sets.{label}.sha256", f"{member.name} does not match its checksum", file=path)
        out[label] = read_modal_set(member)
    return out
