"""``python pipeline.py [options]``: the main job, the same as ``python -m brm run [options]``
(brm/cli/run.py documents the options and exit codes)."""

import sys

from brm.cli import start_workers
from brm_kernel.cli import EXIT_INTERRUPTED, interrupted


def main(argv=None) -> int:
    """The main job on the command line ``argv`` (default ``sys.argv[1:]``); its exit code."""
    start_workers("run")
    try:
        from brm.cli import run
    except (KeyboardInterrupt, ImportError) as e:  # Ctrl-C while the run's modules load: one line, as in the run
        if not interrupted(e):
            raise
        print("pipeline.py: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return run.main(run.parse_args(sys.argv[1:] if argv is None else argv))


if __name__ == "__main__":
    sys.exit(main())
