"""brm.cache: the study cache round-trips results exactly, reuses them only under the same key,
and recomputes (and says so) for a truncated, edited, foreign or hostile entry; a cached rerun of
the main job is byte-identical in its modal files and report CSVs."""

import json
import shutil

import numpy as np
import pandas as pd
import pytest

import pipeline
from brm.cache import StudyCache, study_key, without_transient
from brm.report.config import RunConfig
from brm.studies.truth import ModelTruth
from brm_dyn.control.laws import Feedforward


def _sample():
    truth = ModelTruth("beam", 5, 10, np.linspace(0, 1, 3), np.arange(6.0).reshape(3, 2), np.full((3, 2), np.nan),
                       np.array([[np.inf, -0.0]] * 3), np.ones((3, 2), bool), np.arange(6).reshape(3, 2),
                       {1: "transmitter bending"}, pd.DataFrame({"mode": [1, 2], "hz": [1.5, 2.25],
                                                                  "type": ["bending", "torsion"],
                                                                  "ok": [True, False]}),
                       {0.0: np.array([1e-3, 2e-3])}, {45.0: 1.25}, {45.0: "Ritz on 8-block interior bases"}, 0.75, 1234, {"rigid": {"passed": True}})
    return {("transmitter", "beam"): truth, "scalar": np.float64(0.1) + 0.2, "ff": Feedforward("none"),
            "tuple": (1, 2.5, "x", None), "empty": pd.DataFrame()}


def test_round_trip_is_exact(tmp_path):
    cache = StudyCache(tmp_path)
    cache.store("truth", "k1", _sample())
    hit, got = cache.load("truth", "k1")
    assert hit and cache.notes["truth"].startswith("reused")
    want = _sample()
    t, w = got[("transmitter", "beam")], want[("transmitter", "beam")]
    for name in ("alpha_rad", "hz", "estimate_pct", "stated_error_pct", "trusted", "ids"):
        a, b = getattr(t, name), getattr(w, name)
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name
    assert t.truth.to_csv() == w.truth.to_csv() and t.labels == w.labels and t.checks == w.checks
    assert type(got["scalar"]) is np.float64 and got["scalar"] == want["scalar"]
    assert got["ff"] is Feedforward.NONE and got["tuple"] == want["tuple"] and got["empty"].empty


@pytest.mark.parametrize("damage", ["truncated", "edited", "foreign", "not an archive"])
def test_damaged_entry_is_recomputed_and_said(tmp_path, damage):
    cache = StudyCache(tmp_path)
    cache.store("truth", "k1", _sample())
    path = tmp_path / ".cache" / "truth.npz"
    data = path.read_bytes()
    if damage == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif damage == "edited":  # a valid archive whose first array was changed after it was written
        with np.load(path) as z:
            entries = {k: z[k] for k in z.files}
        entries["a0"] = entries["a0"] + 1.0
        np.savez(path, **entries)
    elif damage == "not an archive":
        path.write_bytes(b"not a zip file")
    key = "k2" if damage == "foreign" else "k1"
    fresh = StudyCache(tmp_path)
    assert fresh.load("truth", key) == (False, None)
    assert fresh.notes["truth"].startswith("recomputed")


def test_only_project_classes_are_ever_built(tmp_path):
    """A hand-made entry naming another module's class is refused, whatever its digest."""
    from brm.cache import _digest
    manifest = json.dumps({"t": "dataclass", "cls": "subprocess:Popen", "v": {"args": {"t": "plain", "v": "true"}}})
    (tmp_path / ".cache").mkdir()
    np.savez(tmp_path / ".cache" / "truth.npz", manifest=np.array(manifest), key=np.array("k"),
             digest=np.array(_digest(manifest, [])))
    cache = StudyCache(tmp_path)
    assert cache.load("truth", "k") == (False, None) and "ValueError" in cache.notes["truth"]


def test_key_follows_every_input(tmp_path):
    cfg = RunConfig(out=tmp_path)
    base = study_key("truth", cfg, {"a.json": "1"}, "superlu", "code")
    assert study_key("truth", RunConfig(out=tmp_path / "other", quiet=True), {"a.json": "1"}, "superlu", "code") == base
    for other in (study_key("control", cfg, {"a.json": "1"}, "superlu", "code"),
                  study_key("truth", RunConfig(out=tmp_path, n_modes=6), {"a.json": "1"}, "superlu", "code"),
                  study_key("truth", cfg, {"a.json": "2"}, "superlu", "code"),
                  study_key("truth", cfg, {"a.json": "1"}, "pardiso", "code"),
                  study_key("truth", cfg, {"a.json": "1"}, "superlu", "code2")):
        assert other != base


def test_uncacheable_value_is_not_stored(tmp_path):
    cache = StudyCache(tmp_path)
    cache.store("control", "k", {"f": lambda: 1})
    assert not (tmp_path / ".cache" / "control.npz").exists() and cache.notes["control"].startswith("not cached")


RUN = ["--models", "beam", "--mesh", "coarse", "--alpha-points", "3", "--quiet", "--skip", "control"]


def _outputs(out):
    return {p.relative_to(out).as_posix(): p.read_bytes()
            for sub in ("modal", "report") for p in sorted((out / sub).iterdir()) if p.suffix in (".json", ".npz", ".csv")}


def test_cached_rerun_is_byte_identical_and_a_corrupt_entry_is_recomputed(tmp_path):
    out = tmp_path / "out"
    assert pipeline.main(["--out", str(out), *RUN]) == 0
    first = _outputs(out)
    assert pipeline.main(["--out", str(out), *RUN]) == 0
    assert _outputs(out) == first
    text = (out / "report" / "report.md").read_text()
    assert "- truth: reused (inputs unchanged)" in text and "- convergence: reused" in text
    entry = out / ".cache" / "truth.npz"
    entry.write_bytes(entry.read_bytes()[:100])
    assert pipeline.main(["--out", str(out), *RUN]) == 0
    assert _outputs(out) == first
    assert "- truth: recomputed: the cache entry could not be read" in (out / "report" / "report.md").read_text()
    # an entry from another configuration (another α grid) is foreign here
    other = tmp_path / "other"
    assert pipeline.main(["--out", str(other), *RUN[:5], "5", *RUN[6:]]) == 0
    shutil.copy(other / ".cache" / "truth.npz", entry)
    assert pipeline.main(["--out", str(out), *RUN]) == 0
    assert _outputs(out) == first
    assert "- truth: recomputed: the cache entry was computed from other inputs" in (
        out / "report" / "report.md").read_text()
    assert pipeline.main(["--out", str(out), *RUN, "--no-cache"]) == 0
    assert _outputs(out) == first and "Study cache" not in (out / "report" / "report.md").read_text()


def test_without_transient_resets_live_fields_only():
    """A dataclass's transient fields (live solver objects) come back at their defaults, the others
    as they are; a value that is no dataclass is itself."""
    from brm.studies.attachment_fit import ComparisonSolves

    c = ComparisonSolves(modes=pd.DataFrame({"a": [1]}), full_solves=(1, 0.5), seconds=0.5, evaluator=object())
    stripped = without_transient(c)
    assert stripped.evaluator is None and stripped.modes is c.modes and stripped.full_solves == (1, 0.5)
    assert without_transient([1, 2]) == [1, 2]
