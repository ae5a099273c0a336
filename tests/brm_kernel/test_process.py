"""Worker processes: forked from a server that imported their modules first."""

import json
import os
import subprocess
import sys
import textwrap

from tests.fixtures.threads import env_without_thread_counts


def test_a_worker_starts_with_the_preloaded_modules_imported(tmp_path):
    """In a fresh process (the forkserver is one per process): a module named in ``preload`` is
    in a worker's sys.modules before its job imports anything, one not named is not."""
    (tmp_path / "probe.py").write_text(textwrap.dedent("""
        import sys

        def imported(names):
            return [n in sys.modules for n in names]
    """))
    script = textwrap.dedent("""
        from concurrent.futures import ProcessPoolExecutor
        from brm_kernel.process import worker_context
        from probe import imported

        with ProcessPoolExecutor(1, mp_context=worker_context(["brm_kernel.thesis"])) as pool:
            print(pool.submit(imported, ["brm_kernel.thesis", "brm_kernel.safe_read"]).result())
    """)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])}
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[True, False]"


def test_workers_run_their_thread_pools_on_one_thread_unless_the_environment_says(tmp_path):
    """A worker's OMP/OpenBLAS/MKL thread counts are 1 (its numpy's BLAS too), the starting
    process's environment is left as it was, and where the user set a count the environment
    reaches the worker as it is (none of the three added)."""
    (tmp_path / "probe.py").write_text(textwrap.dedent("""
        import os

        def counts():
            import numpy  # noqa: F401 — loads the BLAS the pools are read from
            from threadpoolctl import threadpool_info
            return ([os.environ.get(n) for n in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")],
                    sorted({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}))
    """))
    script = textwrap.dedent("""
        import os
        from concurrent.futures import ProcessPoolExecutor
        from brm_kernel.process import worker_context
        from probe import counts

        with ProcessPoolExecutor(1, mp_context=worker_context()) as pool:
            print(pool.submit(counts).result(), os.environ.get("OPENBLAS_NUM_THREADS"))
    """)
    env = env_without_thread_counts()
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), *sys.path])
    for extra, expected in (({}, "(['1', '1', '1'], [1]) None"),
                            ({"OPENBLAS_NUM_THREADS": "2"}, "([None, '2', None], [2]) 2")):
        out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                             env={**env, **extra})
        assert out.returncode == 0, out.stderr
        assert out.stdout.strip() == expected


def test_beside_workers_this_process_runs_on_one_thread_and_gets_its_pools_back():
    """one_thread_beside_workers: the BLAS pools at one thread inside the block and at their
    count again after it (a fresh process whose environment sets no count); with a count set by
    the user, left alone."""
    script = textwrap.dedent("""
        import json
        import numpy  # noqa: F401 — loads the BLAS
        from threadpoolctl import threadpool_info
        from brm_kernel.process import one_thread_beside_workers

        def blas():
            return sorted({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"})

        before = blas()
        with one_thread_beside_workers():
            inside = blas()
        print(json.dumps([before, inside, blas()]))
    """)
    env = env_without_thread_counts()
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, env=env)
    assert out.returncode == 0, out.stderr
    before, inside, after = json.loads(out.stdout)
    assert inside == [1] and after == before
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                         env={**env, "OPENBLAS_NUM_THREADS": "2", "MKL_NUM_THREADS": "2"})
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == [[2], [2], [2]]
