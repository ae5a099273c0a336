"""What a user waits for on the small commands: wall time and process CPU time of
`python -m brm_dyn simulate --gain 5.03e7 --out D` (the 20 s engagement with its CSV, plot, JSON
and .mat) with numba's cache warm and cold, and of `python -m brm_dyn freefree` on two pairs of
sets (the thesis collection, and an FE pair: the coarse solid's cantilever modes of both bodies,
computed here by fem), each in a fresh process, beside floors run in the same sitting:
`python -c pass`, `import numpy, scipy.linalg` (what every command imports) and the imports
the two commands cannot do without (numba for the run, matplotlib's Figure for the plot).

Warm: NUMBA_CACHE_DIR is a directory of this script filled by one untimed run first. Cold: an
empty NUMBA_CACHE_DIR for every run (a fresh clone's first simulation; numba compiles the
right-hand side and the integrator). CPU is the child's user + system time (os.wait4), the
number a loaded machine disturbs least; wall is what the user feels. Targets (issue 23): simulate
warm ≤ 3 s wall, freefree ≤ 2 s. Printed, not asserted; compare rows of one run of this script.

Run: python bench/cli_latency.py [--repeat N] [--cold-repeat M] [--no-cold] [--baseline-repo DIR]
     (16 min wall with --baseline-repo at load 18; a cold run is ~20 s of CPU)
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TARGETS_S = {"simulate (warm)": 3.0, "freefree thesis pair": 2.0, "freefree FE pair": 2.0}


def timed(argv, env: dict) -> tuple[float, float]:
    """(wall s, CPU s = user + system) of one child process running ``argv`` in the checkout that
    ``env`` puts first on PYTHONPATH (``python -m`` puts its working directory first); raises if it fails."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, cwd=env["PYTHONPATH"].split(os.pathsep)[0], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode(errors="replace")
    proc.stderr.close()
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, argv))} exited {proc.returncode}: {err.strip()[-400:]}")
    return wall, usage.ru_utime + usage.ru_stime


def environment(repo: Path = REPO, **extra) -> dict:
    """os.environ with ``repo`` first on PYTHONPATH (the code timed) and ``extra``."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(repo), os.environ.get("PYTHONPATH")])))
    env.update(extra)
    return env


def fe_pair(directory: Path) -> tuple[Path, Path]:
    """The coarse solid's cantilever modes of both bodies, written as modal sets into ``directory``."""
    from fem.body import preset
    from fem.modal_export import as_modal_set
    from fem.model import build_model
    from fem.modes import cantilever_modes
    from modal_data import write_modal_set

    return tuple(write_modal_set(directory, as_modal_set(cantilever_modes(build_model(preset(b), "solid", "coarse"))))
                 for b in ("transmitter", "receiver"))


def thesis_collection(directory: Path) -> Path:
    from modal_data import write_collection
    from modal_data.thesis_sets import THESIS_DESCRIPTION, thesis_modal_sets

    return write_collection(directory / "thesis.json", THESIS_DESCRIPTION, thesis_modal_sets())


def row(name: str, runs: list) -> str:
    wall, cpu = [w for w, _ in runs], [c for _, c in runs]
    target = TARGETS_S.get(name)  # a [baseline] row has none
    verdict = "" if target is None else f"  target ≤ {target:g} s: {'met' if min(wall) <= target else 'NOT met'} (min wall)"
    return (f"{name:34s} {len(runs):>4d} {min(wall):8.2f} {statistics.median(wall):8.2f} {min(cpu):8.2f} "
            f"{statistics.median(cpu):8.2f}{verdict}")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=3, help="runs of each warm command and floor (default 3)")
    p.add_argument("--cold-repeat", type=int, default=1, dest="cold_repeat", help="cold simulate runs (default 1)")
    p.add_argument("--no-cold", action="store_true", dest="no_cold", help="skip the cold-cache simulate runs")
    p.add_argument("--baseline-repo", type=Path, dest="baseline_repo", metavar="DIR",
                   help="also time the three commands with another checkout's code (e.g. an older commit's "
                        "worktree), interleaved with this one's; its rows are marked [baseline]")
    args = p.parse_args()
    py = sys.executable
    with tempfile.TemporaryDirectory(prefix="cli_latency_") as tmp:
        tmp = Path(tmp)
        (tmp / "fe").mkdir()
        transmitter, receiver = fe_pair(tmp / "fe")
        thesis = thesis_collection(tmp)
        floors = {
            "python -c pass": [py, "-c", "pass"],
            "import numpy, scipy.linalg": [py, "-c", "import numpy, scipy.linalg"],
            "import numba": [py, "-c", "import numba"],
            "import matplotlib.figure": [py, "-c", "import matplotlib.figure"],
        }
        commands = {name: (argv, environment()) for name, argv in floors.items()}
        simulate = [py, "-m", "brm_dyn", "simulate", "--gain", "5.03e7", "--out", str(tmp / "sim")]
        timed_commands = {
            "simulate (warm)": simulate,
            "freefree thesis pair": [py, "-m", "brm_dyn", "freefree", "--transmitter", str(thesis), "--receiver",
                                     str(thesis), "--out", str(tmp / "ff")],
            "freefree FE pair": [py, "-m", "brm_dyn", "freefree", "--transmitter", str(transmitter), "--receiver",
                                 str(receiver), "--out", str(tmp / "ff")],
        }
        repos = {"": REPO, **({"[baseline] ": args.baseline_repo.resolve()} if args.baseline_repo else {})}
        for tag, repo in repos.items():
            warm = environment(repo, NUMBA_CACHE_DIR=str(tmp / f"numba_warm{len(tag)}"))
            timed(simulate, warm)  # fills the warm cache (compiles once)
            commands.update({tag + name: (argv, warm) for name, argv in timed_commands.items()})
        results = {name: [] for name in commands}
        for _ in range(args.repeat):  # interleaved: a load change on the shared machine hits every row alike
            for name, (argv, env) in commands.items():
                results[name].append(timed(argv, env))
        if not args.no_cold:
            for tag, repo in repos.items():
                results[tag + "simulate (cold numba cache)"] = [
                    timed(simulate, environment(repo, NUMBA_CACHE_DIR=tempfile.mkdtemp(dir=tmp, prefix="numba_cold_")))
                    for _ in range(args.cold_repeat)]
    load = os.getloadavg()
    print(f"CLI latency, fresh process each; load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} "
          f"on {os.cpu_count()} cores (a shared machine stretches wall, CPU less)")
    print(f"{'':34s} {'runs':>4s} {'wall min':>8s} {'median':>8s} {'CPU min':>8s} {'median':>8s}   (s)")
    for name, runs in results.items():
        print(row(name, runs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
