"""The report (brm/report/report.py): sections numbered in order, and prose numbers that follow
the run's data (a density override changes them) rather than the thesis's defaults."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pipeline
from brm.report import report
from modal_data import read_modal_set


def test_sections_are_numbered_in_order(tmp_path, monkeypatch):
    def title(inputs, d):
        return "# Title\n"

    def first(inputs, d):
        (Path(d) / "first.csv").write_text("x\n1\n")
        return "## First\n\ntext\n"

    def sub(inputs, d):
        return "### A subsection\n"

    def second(inputs, d):
        return "## Second\n"

    monkeypatch.setattr(report, "SECTIONS", (title, first, sub, second))
    text = report.write(tmp_path, inputs=None).read_text()
    assert text == "# Title\n\n## 1. First\n\ntext\n\n### A subsection\n\n## 2. Second\n"
    assert (tmp_path / "first.csv").is_file()


@pytest.fixture(scope="module")
def heavier(tmp_path_factory) -> Path:
    """A beam run with both densities doubled (B* stays put: the mass ratio is unchanged)."""
    out = tmp_path_factory.mktemp("heavier")
    cfg = out / "cfg.toml"
    cfg.write_text("[bodies.transmitter]\ndensity = 466.46\n[bodies.receiver]\ndensity = 200.02\n")
    assert pipeline.main(["--out", str(out), "--config", str(cfg), "--models", "beam", "--mesh", "coarse",
                          "--alpha-points", "3", "--quiet", "--skip", "control,truth"]) == 0
    return out


def test_density_override_changes_the_prose(heavier):
    text = (heavier / "report" / "report.md").read_text()
    t = read_modal_set(heavier / "modal" / "transmitter.beam.json")
    m = t.material
    torsion = np.sqrt(m["youngs_modulus"] / (2 * (1 + m["poisson_ratio"])) / m["density"]) / (4 * t.geometry["length"])
    assert f"(1/4L)√(G/ρ) = {torsion:.2f} Hz" in text and "25.38" not in text
    assert "√(466.46/200.02)" in text and "233.23" not in text
    assert f"{100 * (t.M_AR[0, 0] / 2267.6 - 1):+.3f} %" in text  # against the printed Figure 11 mass
    assert "Bodies from Figure 11 with the run's overrides" in text and "are Figure 11's" not in text


def test_importing_and_plotting_leave_the_matplotlib_backend(tmp_path):
    """The report draws through matplotlib's Figure: no backend switch on import or on use."""
    code = (f"import matplotlib; matplotlib.use('svg'); import brm.report.report, brm.report.plots; "
            f"from brm_dyn.freefree.thesis_case import thesis_free_free; "
            f"brm.report.freefree_output.plot_frequencies(thesis_free_free([0.0, 1.0]), {str(tmp_path / 'f.png')!r}); "
            f"print(matplotlib.get_backend())")
    env = {**os.environ, "PYTHONPATH": str(Path(report.__file__).resolve().parents[2])}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    assert out.stdout.strip() == "svg" and (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"


def test_figures_drawn_while_waiting_for_the_workers_are_the_report_s(tmp_path, monkeypatch):
    """A run whose report waits for a background study (the control study) draws its figures
    ahead (report.draw_ahead) and writes those bytes; each equals the figure drawn into a file
    from the same inputs."""
    seen = {}

    def recorded(inputs):
        seen["inputs"], seen["figures"] = inputs, report_draw_ahead(inputs)
        return seen["figures"]

    report_draw_ahead = report.draw_ahead
    monkeypatch.setattr(report, "draw_ahead", recorded)
    out = tmp_path / "out"
    assert pipeline.main(["--out", str(out), "--models", "beam", "--mesh", "coarse", "--alpha-points", "3",
                          "--quiet", "--skip", "truth", "--only", "control"]) == 0
    assert set(seen["figures"]) == {"mode_shapes_transmitter.png", "coupling_bars.png", "freefree_beam.png"}
    for name, png in seen["figures"].items():
        assert (out / "report" / name).read_bytes() == png
        report.figures(seen["inputs"])[name](tmp_path / name)
        assert (tmp_path / name).read_bytes() == png
