"""Size, write time and first paint of report/index.html (brm.report.web).

Runs the pipeline with the given options and times ``brm.report.web.write`` inside it (the
report stage), then loads the page in headless Chromium (Playwright driving the system's
chromium) and prints its first contentful paint and the time until its scripts are ready,
beside a baseline page in the same browser that holds plotly.js alone (whose parse and compile
are most of the page's cost).

Measured 2026-12-21 on the shared 2-core machine under load (load average 12–15, other
sessions running tests), the default run (beam, shell, solid; default meshes; 181 angles;
four truth angles): page 12.16 MB, written in 2.5–2.7 s (5.3 s before the expansion was
vectorized over the angles); first contentful paint 1.1 s; see docs/MEASUREMENTS.md.

Prints; asserts nothing. Usage: python bench/web_page.py OUT [pipeline options...]
(e.g. ``python bench/web_page.py /tmp/web_default --quiet`` for the default run).
"""

import shutil
import sys
import time
from pathlib import Path

from plotly.offline import get_plotlyjs

import pipeline
from brm.report import web

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def run_timed(out: Path, options: list) -> float:
    """Run the pipeline; returns the wall time of web.write inside it (s)."""
    original, spent = web.write, []

    def timed(report_dir, inputs):
        t0 = time.perf_counter()
        path = original(report_dir, inputs)
        spent.append(time.perf_counter() - t0)
        return path
    web.write = timed
    try:
        code = pipeline.main(["--out", str(out), *options])
    finally:
        web.write = original
    print(f"pipeline exit code {code}")
    return spent[0]


def browser_times(page: Path, baseline: Path) -> None:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--enable-unsafe-swiftshader"])
        for label, path, ready in (("plotly.js alone", baseline, "window.baselineReady"),
                                   ("report page", page, "window.brmPage")):
            pg = b.new_page(viewport={"width": 1300, "height": 950})
            t0 = time.perf_counter()
            pg.goto(path.resolve().as_uri())
            pg.wait_for_function(f"{ready} !== undefined", timeout=600_000)
            wall = time.perf_counter() - t0
            fcp = pg.evaluate("(performance.getEntriesByName('first-contentful-paint')[0] || {}).startTime")
            print(f"{label:16s}: first contentful paint {fcp / 1e3 if fcp else float('nan'):.2f} s, "
                  f"scripts ready after {wall:.2f} s")
            pg.close()
        b.close()


def main(argv) -> None:
    out, options = Path(argv[0]), argv[1:]
    write_s = run_timed(out, options)
    page = out / "report" / "index.html"
    print(f"index.html: {page.stat().st_size / 1e6:.2f} MB, written in {write_s:.2f} s")
    if CHROMIUM is None:
        print("no chromium on the PATH: browser timings skipped")
        return
    baseline = out / "plotly_baseline.html"
    baseline.write_text("<!DOCTYPE html><html><body><p>baseline</p><script>" + get_plotlyjs()
                        + "</script><script>window.baselineReady = 1;</script></body></html>")
    browser_times(page, baseline)


if __name__ == "__main__":
    main(sys.argv[1:])
