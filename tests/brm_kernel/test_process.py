"""Worker processes: forked from a server that imported their modules first."""

import os
import subprocess
import sys
import textwrap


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
