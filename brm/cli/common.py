"""What every ``python -m brm_dyn`` command that writes into ``--out`` shares: create the
directory, hold its exclusive lock while working, and map every failure to the exit codes and
the one-line message of brm_kernel.cli.run_cli; the loop-formulation options, the bad-option
error and the --modal-set pair that ``simulate`` and ``sweep`` both read."""

from pathlib import Path

from brm_kernel.errors import InputError


def run_in_directory(prog: str, out, work) -> int:
    """``work(out)`` (returns an exit code) with ``out`` created and locked; the project's
    InputError family exits 2; an internal error's log goes into ``out``."""
    from brm_kernel.atomic import exclusive_lock
    from brm_kernel.cli import run_cli

    out = Path(out)

    def body() -> int:
        out.mkdir(parents=True, exist_ok=True)
        with exclusive_lock(out):
            return work(out)

    return run_cli(prog, body, log_dir=out)


def add_formulation_options(p) -> None:
    """The loop-formulation options shared by ``simulate`` and ``sweep``: --feedforward,
    --sample-period, --loop-delay, --fixed-step (dest feedforward, sample_period, loop_delay,
    fixed_step)."""
    from brm_dyn.control.laws import Feedforward

    p.add_argument("--feedforward", default=Feedforward.NONE.value, choices=[f.value for f in Feedforward],
                   help="Eq 5 feedforward (default none, as the thesis ran)")
    p.add_argument("--sample-period", type=float, dest="sample_period", metavar="T_s",
                   help="zero-order-hold controller at this sample period, s (default: continuous)")
    p.add_argument("--loop-delay", type=float, default=0.0, dest="loop_delay", metavar="D",
                   help="apply each sample's output D s later (needs --sample-period; default 0)")
    p.add_argument("--fixed-step", type=float, dest="fixed_step", metavar="H",
                   help="classical RK4 of step H, s, instead of the adaptive Dormand–Prince 5(4)")


class BadInput(InputError):
    """A command-line value outside its allowed range (the project's InputError: exit 2)."""


bad_option = BadInput.bad_value  # the BadInput for option name = value (allowed: allowed)


def fe_pair(spec: str) -> tuple[str, str]:
    """(transmitter JSON, receiver JSON) of a --modal-set value, both existing files."""
    if "," in spec:
        pair = tuple(s.strip() for s in spec.split(","))
    elif ":" in spec:
        directory, model = spec.rsplit(":", 1)
        pair = tuple(str(Path(directory) / f"{b}.{model}.json") for b in ("transmitter", "receiver"))
    else:
        pair = ()
    if len(pair) != 2:
        raise bad_option("--modal-set", spec, "TRANSMITTER.json,RECEIVER.json or DIR:MODEL")
    for path in pair:
        if not Path(path).is_file():
            raise bad_option("--modal-set", spec, f"existing modal-set files ({path} does not exist)")
    return pair
