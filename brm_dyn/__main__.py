"""``python -m brm_dyn COMMAND …``: the dynamics package's command line. Each command lives in
its own module (``cli_<command>.py``) with ``add_parser(subparsers)`` that registers it and sets
``run(args) -> exit code``; this dispatcher only lists them."""

import argparse
import sys

from brm_dyn import cli_sweep

COMMANDS = (cli_sweep,)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m brm_dyn", description="The BRM dynamics commands.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMANDS:
        module.add_parser(sub)
    args = parser.parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
