"""brm.report.web: report/index.html, checked in a real browser (headless Chromium through
Playwright) on the page of one coarse shell run (built once, only when a browser is there; the
page of the full coarse run is checked without one in tests/test_pipeline.py).

What could fail: a console error or any network request; a figure of report.md not drawn;
the viewers not following their controls or not animating; the page's numbers not the CSV's;
the page's Eq 15–18 shape not the full FE model's own shape (an independent computation,
fem.assembled, shipped beside it) at a truth angle. Screenshots of the viewers are written to
the test's tmp_path for a person to look at.
"""

import re
import shutil
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

import pipeline
from brm.report import web
from fem.attachment import BaseRegion
from fem.body import transmitter
from fem.model import build_mesh
from modal_data import read_modal_set

RUN = ["--models", "shell", "--mesh", "coarse", "--alpha-points", "5", "--only", "truth,control", "--no-cache",
       "--quiet"]  # truth angles on the grid
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
# the browser tests build a run and drive chromium: .ci/run's second tier (pytest -m slow)
BROWSER = pytest.mark.slow
TIMEOUT_MS = 180_000  # a shared 2-core machine renders software WebGL slowly


# --- without a browser ---------------------------------------------------------------------

def test_markdown_subset():
    text = "# T\n\npara *it* **b** `c` B* and A*\n\n| a | b |\n|---|---|\n| 1 | x |\n\n- one\n- two\n\n![alt](p.png)\n"
    out, heads = web.markdown_html(text, lambda src, alt: f"<figure data-source='{src}'>{alt}</figure>")
    assert [h[0] for h in heads] == [1]
    assert "<em>it</em>" in out and "<strong>b</strong>" in out and "<code>c</code>" in out
    assert "B* and A*" in out  # a starred symbol is not emphasis
    assert "<td>1</td><td>x</td>" in out and out.count("<li>") == 2 and "data-source='p.png'" in out


def test_solid_surface_is_the_tubes_boundary():
    counts = {"n_theta": 8, "n_r": 2, "n_z": 3}
    body = transmitter()
    mesh = build_mesh(body, "solid", **counts)
    region = BaseRegion().select(mesh)
    drawn = web.display_mesh(SimpleNamespace(shapes=mesh, attachment={"region_nodes": region.tolist()}))
    quads = 2 * counts["n_theta"] * counts["n_z"] + 2 * counts["n_theta"] * counts["n_r"]  # walls + end faces
    assert drawn.triangles.shape == (2 * quads, 3)
    r = np.hypot(drawn.points[:, 0], drawn.points[:, 1])
    z = drawn.points[:, 2]
    on_surface = (np.isclose(r, 0.5 * body.inner_diameter) | np.isclose(r, 0.5 * body.outer_diameter)
                  | np.isclose(z, 0.0) | np.isclose(z, body.length))
    assert on_surface.all()
    assert np.allclose(drawn.points[drawn.clamped, 2], 0.0) and drawn.clamped.size == region.size  # the base face


# --- in Chromium ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api", reason="Playwright for Python not installed (pip install -e '.[web]')")
    if CHROMIUM is None:
        pytest.skip("no chromium on the PATH (apt-get install chromium)")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--enable-unsafe-swiftshader"])
        yield b
        b.close()


@pytest.fixture(scope="module")
def run_dir(browser, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("web_run")
    assert pipeline.main(["--out", str(out), *RUN]) == 0
    return out


@pytest.fixture(scope="module")
def page(browser, run_dir):
    """One page for the module (a load costs tens of seconds of software WebGL on a busy
    machine); each test sets the controls it reads. Console errors and requests are recorded
    from the start."""
    context = browser.new_context(viewport={"width": 1300, "height": 950})
    pg = context.new_page()
    pg.set_default_timeout(TIMEOUT_MS)
    pg.errors, pg.requests = [], []
    pg.on("console", lambda m: pg.errors.append(m.text) if m.type == "error" else None)
    pg.on("pageerror", lambda e: pg.errors.append(str(e)))
    url = (run_dir / "report" / "index.html").resolve().as_uri()

    def count(route):
        pg.requests.append(route.request.url)
        route.continue_() if route.request.url == url else route.abort()
    context.route("**/*", count)
    pg.on("request", lambda r: pg.requests.append(r.url))
    pg.goto(url)
    pg.wait_for_function("window.brmPage !== undefined")
    _animate(pg, False)  # software WebGL: animate only where a test looks at it
    pg.url_ = url
    yield pg
    context.close()


def _animate(pg, on: bool):
    pg.evaluate(f"Object.values(window.brmPage.viewers).forEach(v => {{ v.animator.playing = {str(on).lower()}; }})")


def _show(pg, selector):
    pg.locator(selector).scroll_into_view_if_needed()
    pg.wait_for_function(f"document.querySelector({selector!r}).querySelector('canvas, svg.main-svg') !== null")


def _plot_data(pg, div_id, trace=0, key="x"):
    return pg.evaluate(f"Array.from(document.getElementById({div_id!r}).data[{trace}][{key!r}])")


@BROWSER
def test_loads_with_no_console_error_and_no_request(page):
    for fig in page.evaluate("Array.from(document.querySelectorAll('.brm-figure')).map(f => f.id)"):
        _show(page, f"#{fig}")
    page.wait_for_timeout(500)
    assert page.errors == []
    assert set(page.requests) == {page.url_}  # the page itself, nothing else


@BROWSER
def test_every_figure_of_the_report_is_drawn(page, run_dir):
    md = (run_dir / "report" / "report.md").read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    sources = page.evaluate("Array.from(document.querySelectorAll('.brm-figure')).map(f => f.dataset.source)")
    assert [s for s in sources if s != "page"] == images
    assert page.locator("#cantilever-viewer").count() == 1 and page.locator("#assembled-viewer").count() == 1
    for fig in page.evaluate("Array.from(document.querySelectorAll('.brm-figure')).map(f => f.id)"):
        _show(page, f"#{fig}")
        assert page.locator(f"#{fig} canvas, #{fig} svg.main-svg").count() > 0, fig


@BROWSER
def test_mode_choice_changes_the_viewer_and_it_animates(page, run_dir, tmp_path):
    _show(page, "#cantilever-viewer")
    first = _plot_data(page, "cv-plot", key="intensity")
    page.select_option("#cv-mode", "1")
    page.wait_for_function("document.getElementById('cv-plot').data[0].intensity.length > 0")
    second = _plot_data(page, "cv-plot", key="intensity")
    assert len(first) == len(second) and not np.allclose(first, second)
    s = read_modal_set(run_dir / "modal" / "transmitter.shell.json")
    info = page.inner_text("#cv-info")
    assert f"{s.frequencies_hz[1]:.4f} Hz" in info and s.mode_types[1] in info
    _animate(page, True)
    try:
        frames = page.evaluate("window.brmPage.viewers.cantilever.animator.frames")
        shots = [page.locator("#cv-plot").screenshot()]
        page.wait_for_function(f"window.brmPage.viewers.cantilever.animator.frames > {frames + 2}")
        shots.append(page.locator("#cv-plot").screenshot(path=tmp_path / "cantilever_viewer.png"))
    finally:
        _animate(page, False)
    assert shots[0] != shots[1]
    print(f"screenshot: {tmp_path / 'cantilever_viewer.png'}")


@BROWSER
def test_alpha_slider_changes_the_assembled_shape(page, tmp_path):
    _show(page, "#assembled-viewer")
    state = "window.brmPage.viewers.assembled.state"
    before = page.evaluate(f"Array.from({state}.shapes[1])")
    page.eval_on_selector("#av-alpha", "e => { e.value = 2; e.dispatchEvent(new Event('input')); }")
    assert page.evaluate(f"{state}.alpha") == 2
    after = page.evaluate(f"Array.from({state}.shapes[1])")
    assert len(before) == len(after) and not np.allclose(before, after)
    page.locator("#av-plot").screenshot(path=tmp_path / "assembled_viewer.png")
    print(f"screenshot: {tmp_path / 'assembled_viewer.png'}")


@BROWSER
def test_synthesis_shape_is_the_full_models_at_a_truth_angle(page, tmp_path):
    """The page's Eq 15–18 shape (its own linear combination of the shipped Φ_R, Φ_E with the
    coefficients of brm_dyn.freefree.expansion) against the full FE model's mode it ships beside it:
    same shape and unit modal amplitude for a single (non-degenerate) root."""
    _show(page, "#assembled-viewer")
    state = "window.brmPage.viewers.assembled.state"
    page.eval_on_selector("#av-alpha", "e => { e.value = 1; e.dispatchEvent(new Event('input')); }")  # 45°
    page.select_option("#av-root", "0")
    cms = np.concatenate(page.evaluate(f"{state}.shapes.map(s => Array.from(s))"))
    assert page.is_enabled("#av-full")
    page.check("#av-full")
    full = np.concatenate(page.evaluate(f"{state}.shapes.map(s => Array.from(s))"))
    assert page.evaluate(f"{state}.full")
    mac_shown = float(re.search(r"MAC with the synthesis ([0-9.]+)", page.inner_text("#av-info")).group(1))
    assert mac_shown > 0.999
    cosine = cms @ full / np.linalg.norm(cms) / np.linalg.norm(full)
    assert cosine > 0.999
    assert np.linalg.norm(full) / np.linalg.norm(cms) == pytest.approx(1.0, rel=0.02)
    page.locator("#av-plot").screenshot(path=tmp_path / "assembled_viewer_full_model.png")


@BROWSER
def test_clicking_a_free_free_point_opens_that_mode(page):
    fig = page.evaluate("Array.from(document.querySelectorAll('.brm-figure')).find(f => f.dataset.source.startsWith('freefree_')).id")
    _show(page, f"#{fig}")
    div = f"{fig}-plot"
    # the pixel of the full FE model's marker at α index 2, root 3 (customdata [root, α index, MAC])
    xy = page.evaluate(f"""(() => {{
        const gd = document.getElementById({div!r}), L = gd._fullLayout;
        const t = gd.data.find(d => d.name === 'full FE model');
        const i = t.customdata.findIndex(c => c[0] === 3 && c[1] === 2);
        const box = gd.getBoundingClientRect();
        return [box.left + L._size.l + L.xaxis.l2p(t.x[i]), box.top + L._size.t + L.yaxis.l2p(t.y[i])];
    }})()""")
    page.mouse.move(*xy)
    page.mouse.click(*xy)
    page.wait_for_function("window.brmPage.viewers.assembled.state.alpha === 2")
    state = page.evaluate("window.brmPage.viewers.assembled.state")
    assert page.evaluate("window.brmPage.data.assembled.shell.roots")[state["root"]] == 3


@BROWSER
def test_a_table_number_equals_the_csv(page, run_dir):
    checks = pd.read_csv(run_dir / "report" / "checks.csv")
    table = page.locator("h2:has-text('Self-checks') ~ .table-wrap table").first
    head = table.locator("thead th").all_inner_texts()
    rows = [r.locator("td").all_inner_texts() for r in table.locator("tbody tr").all()]
    assert len(rows) == len(checks)
    col = head.index("value")
    for cells, value in zip(rows, checks["value"]):
        assert float(cells[col]) == float(format(value, ".3g"))
    # sorting by a click on the heading: the column comes back ascending, same multiset
    table.locator("thead th").nth(col).click()
    sorted_cells = [float(r.locator("td").nth(col).inner_text()) for r in table.locator("tbody tr").all()]
    assert sorted_cells == sorted(float(format(v, ".3g")) for v in checks["value"])


@BROWSER
def test_screenshot_of_each_viewer(page, tmp_path):
    for viewer in ("cantilever-viewer", "assembled-viewer"):
        _show(page, f"#{viewer}")
        page.wait_for_timeout(300)
        page.locator(f"#{viewer}").screenshot(path=tmp_path / f"{viewer}.png")
        assert (tmp_path / f"{viewer}.png").stat().st_size > 10_000
    print(f"screenshots: {tmp_path}")
