"""``python -m brm <command> …`` (and the ``brm`` console script): the one entry point of the
application; the commands are :data:`brm.cli.COMMANDS`. ``python pipeline.py``, ``python -m brm_dyn``
and ``python -m modal_data`` are shims onto it."""

import argparse
import importlib
import sys

from brm.cli import COMMANDS, start_workers
from brm_kernel.cli import EXIT_INTERRUPTED, ArgumentParser, interrupted

DESCRIPTION = "The Bifocal Relay Mirror FE modal pipeline: cantilever modes, coupling, free-free roots, control."


def main(argv=None, prog: str = "python -m brm", commands=None) -> int:
    """Parse ``argv`` (default ``sys.argv[1:]``), run the chosen command, return its exit code.
    ``commands``: the subset of :data:`COMMANDS` offered (the shims offer theirs)."""
    names = list(COMMANDS) if commands is None else list(commands)
    argv = sys.argv[1:] if argv is None else list(argv)
    p = ArgumentParser(prog=prog, description=DESCRIPTION)
    sub = p.add_subparsers(dest="command", required=True, metavar="{" + ",".join(names) + "}")
    chosen = next((a for a in argv if not a.startswith("-")), None)
    for name in names:
        module_name, help_line = COMMANDS[name]
        if name != chosen:  # listed in --help by its one line; its module is not imported
            sub.add_parser(name, help=help_line, add_help=False)
            continue
        start_workers(name)
        try:
            module = importlib.import_module(module_name)
        except (KeyboardInterrupt, ImportError) as e:  # Ctrl-C while the command's modules load: one line
            if not interrupted(e):
                raise
            print(f"{prog} {name}: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        sp = sub.add_parser(name, help=help_line, description=module.__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(sp)
        sp.set_defaults(command_prog=f"{prog} {name}", command_main=module.main)
    args = p.parse_args(argv)
    return args.command_main(args)


def console() -> None:
    """The ``brm`` console script."""
    sys.exit(main(prog="brm"))


if __name__ == "__main__":
    sys.exit(main())
