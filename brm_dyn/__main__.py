"""``python -m brm_dyn <subcommand>``: a small dispatcher; each subcommand lives in its own
module (``cli_<name>.py``) with ``add_arguments(parser)`` and ``main(args) -> exit code``.

- ``freefree``: free-free roots over α from two modal files (``brm_dyn.cli_freefree``);
- ``simulate``: one engagement, CSV time histories, a three-panel plot, the linear closed loop
  as .mat (``brm_dyn.cli_simulate``);
- ``sweep``: thesis Figures 18–20 rerun on a process pool or a Dask cluster (``brm_dyn.cli_sweep``).
"""

import argparse
import sys

from brm_dyn import cli_freefree, cli_simulate, cli_sweep
from modal_data.cli import ArgumentParser

SUBCOMMANDS = {"freefree": cli_freefree, "simulate": cli_simulate, "sweep": cli_sweep}


def main(argv=None) -> int:
    p = ArgumentParser(prog="python -m brm_dyn", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True, metavar="{" + ",".join(SUBCOMMANDS) + "}")
    for name, module in SUBCOMMANDS.items():
        module.add_arguments(sub.add_parser(name, help=module.__doc__.split("\n\n")[0],
                                            description=module.__doc__,
                                            formatter_class=argparse.RawDescriptionHelpFormatter))
    args = p.parse_args(argv)
    return SUBCOMMANDS[args.command].main(args)


if __name__ == "__main__":
    sys.exit(main())
