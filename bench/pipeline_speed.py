"""The main job's wall time per stage on each factorization path, with numba's cache cold and warm.

For each path (SuperLU always; PARDISO and CHOLMOD where installed; forced through the
environment's BRM_FACTORIZATION), runs `python -m brm run ARGS` in a fresh process into a new
`--out` twice: first with an empty numba cache (NUMBA_CACHE_DIR, a new temporary directory: the
first run on a fresh clone), then with that cache filled (a second run into another new --out:
the study cache is per --out, so it is not reused). Prints each run's whole wall time and the
report's stage table side by side. Prints, asserts nothing (the machine's speed drifts: compare
columns of one run of this script, not against numbers from another day).

Run: python bench/pipeline_speed.py [ARGS for python -m brm run, default: none = the default job]
     e.g. python bench/pipeline_speed.py --mesh fine
"""

import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fem.solver import available_methods

REPO = Path(__file__).resolve().parents[1]
ROW = re.compile(r"^(\S.*?)\s{2,}([0-9.]+)$")
WALL_TIME = re.compile(r"^## (\d+\. )?Wall time", re.M)


def stage_times(report: Path) -> dict:
    """{stage: s} from report.md's wall-time table."""
    text = report.read_text()
    block = text[WALL_TIME.search(text).start():].split("```")[1]
    return {m.group(1).strip(): float(m.group(2)) for line in block.splitlines() if (m := ROW.match(line.strip()))}


def run(args, method: str, numba_dir: str, out: Path) -> tuple:
    env = {**os.environ, "BRM_FACTORIZATION": method, "NUMBA_CACHE_DIR": numba_dir}
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "brm", "run", "--quiet", "--out", str(out), *args], cwd=REPO, env=env,
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        raise SystemExit(f"{method}: exit {r.returncode}: {r.stderr.strip()}")
    return wall, stage_times(out / "report" / "report.md")


def main():
    args = sys.argv[1:]
    methods = ["superlu-mmd"] + [m for m in available_methods() if m in ("pardiso", "cholmod")]
    columns, walls = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for method in methods:
            numba_dir = tempfile.mkdtemp(dir=tmp)
            for state in ("cold", "warm"):
                label = f"{method} {state}"
                walls[label], columns[label] = run(args, method, numba_dir, Path(tmp) / label.replace(" ", "_"))
                print(f"{label}: {walls[label]:.1f} s wall", flush=True)
    stages = list(dict.fromkeys(s for col in columns.values() for s in col))
    print(f"\npython -m brm run {' '.join(args)}  ({os.cpu_count()} cores)")
    print(f"{'stage':42s}" + "".join(f"{c:>20s}" for c in columns))
    for s in stages:
        print(f"{s:42s}" + "".join(f"{columns[c].get(s, float('nan')):20.2f}" for c in columns))
    print(f"{'whole process (wall)':42s}" + "".join(f"{walls[c]:20.2f}" for c in columns))
    for method in methods:
        cold, warm = walls[f"{method} cold"], walls[f"{method} warm"]
        print(f"{method}: numba's first-run cost ≈ {cold - warm:.1f} s (cold {cold:.1f} s − warm {warm:.1f} s)")


if __name__ == "__main__":
    main()
