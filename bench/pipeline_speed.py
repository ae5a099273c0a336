"""The main job's wall time per stage on each factorization path, with numba's cache cold and warm.

For each path (SuperLU, the plain install's, and the fastest installed one, PARDISO or CHOLMOD,
where there is one; forced through the environment's BRM_FACTORIZATION), runs `python -m brm run
ARGS` in a fresh process into a new `--out` twice: first with an empty numba cache
(NUMBA_CACHE_DIR, a new temporary directory: the first run on a fresh clone), then with that
cache filled (a second run into another new --out: the study cache is per --out, so it is not
reused). Prints each run's whole wall time, its CPU time over all its processes (the workers
included; half of it is the least wall time two idle cores could reach) and the report's stage
table side by side, and the load average before and after (the machine is shared). Prints,
asserts nothing (the machine's speed drifts: compare columns of one run of this script, not
against numbers from another day).

Run: python bench/pipeline_speed.py [--paths a,b] [ARGS for python -m brm run, default: none = the default job]
     e.g. python bench/pipeline_speed.py --mesh fine; --paths superlu-mmd: that path only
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
SAMPLE_S = 0.5  # how often the run's process tree is read for its CPU time
CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


def stage_times(report: Path) -> dict:
    """{stage: s} from report.md's wall-time table."""
    text = report.read_text()
    block = text[WALL_TIME.search(text).start():].split("```")[1]
    return {m.group(1).strip(): float(m.group(2)) for line in block.splitlines() if (m := ROW.match(line.strip()))}


def run(args, method: str, numba_dir: str, out: Path) -> tuple:
    """(wall s, CPU s of the run's process tree, {stage: s}) of one run."""
    env = {**os.environ, "BRM_FACTORIZATION": method, "NUMBA_CACHE_DIR": numba_dir}
    t0, cpu = time.perf_counter(), {}
    with subprocess.Popen([sys.executable, "-m", "brm", "run", "--quiet", "--out", str(out), *args], cwd=REPO,
                          env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as p:
        while p.poll() is None:
            _tree_cpu(p.pid, cpu)
            time.sleep(SAMPLE_S)
        stderr = p.stderr.read()
    wall = time.perf_counter() - t0
    if p.returncode not in (0, 1):
        raise SystemExit(f"{method}: exit {p.returncode}: {stderr.strip()}")
    return wall, sum(cpu.values()), stage_times(out / "report" / "report.md")


def _tree_cpu(root: int, seen: dict) -> None:
    """Update ``seen`` {pid: user + system CPU s} for ``root`` and its descendants, read from
    /proc (the worker processes are the forkserver's children, which no rusage of ours counts;
    the last SAMPLE_S of each process is missed)."""
    procs = {}
    for name in filter(str.isdigit, os.listdir("/proc")):
        try:
            fields = Path(f"/proc/{name}/stat").read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        procs[int(name)] = (int(fields[1]), (int(fields[11]) + int(fields[12])) / CLOCK_TICKS)
    tree, grew = {root}, True
    while grew:
        more = {pid for pid, (ppid, _) in procs.items() if ppid in tree} - tree
        tree, grew = tree | more, bool(more)
    for pid in tree & procs.keys():
        seen[pid] = max(seen.get(pid, 0.0), procs[pid][1])


def main():
    args = sys.argv[1:]
    methods = ["superlu-nd"] + [m for m in available_methods()[:1] if m in ("pardiso-auto", "pardiso", "cholmod")]  # the plain install first
    if args[:1] == ["--paths"]:  # e.g. --paths superlu-mmd: only those
        methods, args = args[1].split(","), args[2:]
    columns, walls, cpus = {}, {}, {}
    load = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        for method in methods:
            numba_dir = tempfile.mkdtemp(dir=tmp)
            for state in ("cold", "warm"):
                label = f"{method} {state}"
                walls[label], cpus[label], columns[label] = run(args, method, numba_dir,
                                                                Path(tmp) / label.replace(" ", "_"))
                print(f"{label}: {walls[label]:.1f} s wall, {cpus[label]:.1f} s CPU", flush=True)
    stages = list(dict.fromkeys(s for col in columns.values() for s in col))
    print(f"\npython -m brm run {' '.join(args)}  ({os.cpu_count()} cores; load average 1/5/15 min "
          f"{'/'.join(f'{v:.1f}' for v in load)} before, {'/'.join(f'{v:.1f}' for v in os.getloadavg())} after)")
    print(f"{'stage':42s}" + "".join(f"{c:>20s}" for c in columns))
    for s in stages:
        print(f"{s:42s}" + "".join(f"{columns[c].get(s, float('nan')):20.2f}" for c in columns))
    print(f"{'whole process (wall)':42s}" + "".join(f"{walls[c]:20.2f}" for c in columns))
    print(f"{'CPU, all its processes':42s}" + "".join(f"{cpus[c]:20.2f}" for c in columns))
    for method in methods:
        cold, warm = walls[f"{method} cold"], walls[f"{method} warm"]
        cpu_cold, cpu_warm = cpus[f"{method} cold"], cpus[f"{method} warm"]
        print(f"{method}: numba's first-run cost ≈ {cold - warm:.1f} s wall (cold {cold:.1f} s − warm {warm:.1f} s), "
              f"{cpu_cold - cpu_warm:.1f} s CPU")


if __name__ == "__main__":
    main()
