"""The main job with a [uq] table: the stage ``uq`` runs the study, the report (report.md and
index.html) has its section stating N, the seed, the intervals and what was held fixed, its
files are in report/uq/ and read back; a rerun reuses the cached study, ``--skip uq`` leaves
it out, a bad [uq] key is refused before any work naming uq.<key>. The tests that run the main
job are in the second tier (slow)."""

import csv
import dataclasses
import html
import shutil
import tomllib

import pytest

import pipeline
from brm.cache import study_key
from brm.report.config import RunConfig
from brm.report.inputs import ReportInputs
from brm.report.uq_section import uq_section
from brm.uq.config import main_job_uq_config

STAGES = ["--quiet", "--skip", "control,truth,convergence"]  # only what the uq section needs
MAIN = """models = ["beam"]
mesh = "coarse"
n_modes = 5
alpha_points = 3
truth_models = []
"""
UQ = """[uq]
samples = 30
seed = 7
models = ["beam"]
n_modes = 5
alpha_deg = [0, 90]
frequency_scale = 0.1
[uq.controller]
control_modes = 4
[uq.inputs.E]
distribution = "lognormal"
median = 1.0e8
sigma_ln = 0.1
[uq.inputs.gain]
distribution = "lognormal"
median = 5.0e6
sigma_ln = 0.3
"""
TITLE = "Uncertainty and sensitivity (the [uq] table)"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The same run twice (the second from the cache): {"out": OUT, "first_samples": bytes}."""
    d = tmp_path_factory.mktemp("uq_main")
    config = d / "run.toml"
    config.write_text(MAIN + UQ)
    out = d / "out"
    assert pipeline.main(["--out", str(out), "--config", str(config), *STAGES]) == 0
    first = (out / "report" / "uq" / "uq_samples.csv").read_bytes()
    assert pipeline.main(["--out", str(out), "--config", str(config), *STAGES]) == 0
    return {"out": out, "first_samples": first}


@pytest.mark.slow  # two main-job runs (~18 s on the shared cores): .ci/run's second tier
def test_the_report_section_states_n_seed_intervals_and_what_was_held_fixed(runs):
    report = (runs["out"] / "report" / "report.md").read_text()
    section = report[report.index(TITLE):report.index("Self-checks")]
    for fragment in ("N = 30, seed = 7", "Held fixed", "95 % bootstrap intervals of the mean", "Wilson interval",
                     "Control bandwidth", "kcrit_t1_N_m", "nu = 0.3", "P(f1 < f_bw)"):
        assert fragment in section, fragment
    page = html.unescape((runs["out"] / "report" / "index.html").read_text())
    assert TITLE in page and "P(f1 < f_bw)" in page and "N = 30, seed = 7" in page


@pytest.mark.slow  # two main-job runs (~18 s on the shared cores): .ci/run's second tier
def test_the_files_read_back_and_the_rerun_reuses_the_cached_study(runs):
    path = runs["out"] / "report" / "uq" / "uq_samples.csv"
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 30 and all(r["status"] == "ok" and r["seed"] == "7" for r in rows)
    assert all(float(r["kcrit_t1_N_m"]) > 0 for r in rows)
    assert path.read_bytes() == runs["first_samples"]  # the cached study writes the same file
    report = (runs["out"] / "report" / "report.md").read_text()
    assert "- uq: reused (inputs unchanged)" in report


def test_skip_uq_leaves_the_study_out_and_says_so(tmp_path):
    """With --skip uq the stage makes None and the section says how to run it (the section alone:
    brm.pipeline's skipping is the other studies' and tested with them)."""
    cfg = RunConfig(out=tmp_path, uq=main_job_uq_config(tomllib.loads(UQ)["uq"], "uq"), skip=("uq",))
    inputs = ReportInputs(cfg=cfg, sets={}, convergence=None, attachment=None, freefree={}, fig17={},
                          sensitivity=None, coupling={}, calculix=None, checks=None, times={}, layout=None,
                          skipped=cfg.skip)
    text = uq_section(inputs, tmp_path)
    assert text.startswith("## " + TITLE) and "`--skip uq`" in text and not (tmp_path / "uq").exists()
    assert uq_section(dataclasses.replace(inputs, cfg=RunConfig(out=tmp_path)), tmp_path) == ""  # no [uq]: no section


def test_a_bad_uq_key_exits_2_naming_it(tmp_path, capsys):
    config = tmp_path / "run.toml"
    config.write_text(MAIN + UQ.replace("[uq.inputs.gain]", "[uq.inputs.gian]"))
    assert pipeline.main(["--out", str(tmp_path / "out"), "--config", str(config), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "run.toml: uq.inputs.gian" in err[0] and "an input name, one of" in err[0]
    assert not (tmp_path / "out" / "report").exists()


def test_the_uq_table_keys_only_the_uq_study(tmp_path):
    """A change of [uq] recomputes the uq study and no other (brm.cache.study_key)."""
    table = {"samples": 30, "inputs": {"E": {"distribution": "lognormal", "median": 1e8, "sigma_ln": 0.1}}}
    a, b = (RunConfig(out=tmp_path, uq=main_job_uq_config({**table, "seed": s}, "uq")) for s in (1, 2))
    key = {(study, c): study_key(study, cfg, {}, "superlu", "code") for study in ("uq", "truth")
           for c, cfg in (("a", a), ("b", b), ("none", RunConfig(out=tmp_path)))}
    assert key[("uq", "a")] != key[("uq", "b")]
    assert key[("truth", "a")] == key[("truth", "b")] == key[("truth", "none")]


@pytest.mark.slow  # drives chromium (software WebGL on the shared cores): .ci/run's second tier
def test_the_section_is_on_the_web_page_in_a_browser(runs):
    """index.html in Chromium: the section is in the table of contents and on the page, its
    probability table a sortable table whose P equals uq_summary.csv's, no console error."""
    sync_api = pytest.importorskip("playwright.sync_api", reason="Playwright for Python not installed")
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("no chromium on the PATH")
    summary = {r["output"]: r for r in csv.DictReader((runs["out"] / "report" / "uq" / "uq_summary.csv").open())}
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--enable-unsafe-swiftshader"])
        page = browser.new_page()
        page.set_default_timeout(180_000)
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto((runs["out"] / "report" / "index.html").resolve().as_uri())
        page.wait_for_function("window.brmPage !== undefined")
        assert page.locator("#toc a", has_text=TITLE).count() == 1
        heading = page.locator("h2", has_text=TITLE)
        heading.scroll_into_view_if_needed()
        assert heading.is_visible()
        table = page.locator("table.sortable", has=page.locator("th", has_text="P(f1 < f_bw)"))
        cells = table.locator("tbody tr").first.locator("td").all_inner_texts()
        browser.close()
    assert cells[:2] == ["beam", "0"]
    assert float(cells[2]) == pytest.approx(float(summary["below_bandwidth_beam_a0"]["mean"]), rel=1e-3)
    assert float(cells[4]) == pytest.approx(float(summary["below_bandwidth_beam_a0"]["mean_ci_high"]), rel=1e-3)
    assert errors == []
