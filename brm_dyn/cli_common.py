"""What every ``python -m brm_dyn`` command that writes into ``--out`` shares: create the
directory, hold its exclusive lock while working, and map every failure to the exit codes and
the one-line message of modal_data.cli.run_cli."""

from pathlib import Path


def run_in_directory(prog: str, out, work) -> int:
    """``work(out)`` (returns an exit code) with ``out`` created and locked; the project's
    InputError family exits 2; an internal error's log goes into ``out``."""
    from modal_data.atomic import exclusive_lock
    from modal_data.cli import run_cli

    out = Path(out)

    def body() -> int:
        out.mkdir(parents=True, exist_ok=True)
        with exclusive_lock(out):
            return work(out)

    return run_cli(prog, body, log_dir=out if out.is_dir() else None)


def add_formulation_options(p) -> None:
    """The loop-formulation options shared by ``simulate`` and ``sweep``: --feedforward,
    --sample-period, --loop-delay, --fixed-step (dest feedforward, sample_period, loop_delay,
    fixed_step)."""
    p.add_argument("--feedforward", default="none", choices=("none", "transmitter", "full"),
                   help="Eq 5 feedforward (default none, as the thesis ran)")
    p.add_argument("--sample-period", type=float, dest="sample_period", metavar="T_s",
                   help="zero-order-hold controller at this sample period, s (default: continuous)")
    p.add_argument("--loop-delay", type=float, default=0.0, dest="loop_delay", metavar="D",
                   help="apply each sample's output D s later (needs --sample-period; default 0)")
    p.add_argument("--fixed-step", type=float, dest="fixed_step", metavar="H",
                   help="classical RK4 of step H, s, instead of the adaptive Dormand–Prince 5(4)")
