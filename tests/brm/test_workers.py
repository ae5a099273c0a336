"""brm.pipeline's worker processes: a background stage that hands part of its work to the other
workers (HandOff) finishes with its jobs' results; a failing job fails the stage."""

import functools
import operator

import pytest

from brm.pipeline import HandOff, _Workers
from tests.fixtures.threads import env_without_thread_counts


def own_part(needs):
    """A stage's run: its own part returns two jobs and how to combine them."""
    return HandOff((functools.partial(pow, needs["base"], 10), functools.partial(pow, 3, 2)), operator.add)


def failing_part(needs):
    return HandOff((functools.partial(operator.truediv, 1, 0),), operator.neg)


def plain(needs):
    return needs["base"] * 2


def test_a_hand_off_finishes_with_its_jobs_results():
    with _Workers([]) as workers:
        values, seconds = workers.submit_stage(own_part, {"base": 2}).result(timeout=120)
        assert values == 2**10 + 3**2 and seconds > 0
        assert workers.submit_stage(plain, {"base": 21}).result(timeout=120)[0] == 42


def test_this_process_runs_on_one_thread_from_the_first_job_handed_over_to_the_run_s_end():
    """In a fresh process whose environment sets no thread count: the BLAS pools at their count
    on entry (no worker yet: a run whose studies are all cached keeps them), at one thread from
    the first job (a stage's own submit, as the truth stage's, counts too) until the workers stop."""
    import json
    import subprocess
    import sys
    import textwrap

    script = textwrap.dedent("""
        import json
        import numpy  # noqa: F401 — loads the BLAS
        from threadpoolctl import threadpool_info
        from brm.pipeline import _Workers

        def blas():
            return sorted({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"})

        seen = [blas()]
        with _Workers([]) as workers:
            seen.append(blas())
            assert workers.submit(pow, 2, 10).result(timeout=120) == 1024
            seen.append(blas())
        seen.append(blas())
        print(json.dumps(seen))
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                         env=env_without_thread_counts())
    assert out.returncode == 0, out.stderr
    start, entered, working, left = json.loads(out.stdout)
    assert entered == start and working == [1] and left == start


def test_a_failing_job_fails_the_stage():
    with _Workers([]) as workers:
        with pytest.raises(ZeroDivisionError):
            workers.submit_stage(failing_part, {}).result(timeout=120)


@pytest.mark.parametrize("delay_s", [0.3, 2.5])
def test_ctrl_c_stops_the_run_with_one_line(tmp_path, delay_s):
    """Ctrl-C (SIGINT to the whole process group, as a terminal sends it) while the modules load
    or while the workers run: exit 130 and one line, no worker or server traceback."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    p = subprocess.Popen([sys.executable, str(root / "pipeline.py"), "--models", "beam,shell", "--mesh", "coarse",
                          "--alpha-points", "3", "--quiet", "--no-cache", "--out", str(tmp_path / "out")],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                         env={**os.environ, "PYTHONPATH": str(root)})
    time.sleep(delay_s)
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130 and err == "pipeline.py: interrupted\n", (p.returncode, err)
