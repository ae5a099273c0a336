"""The shims' common body: ``python -m brm_dyn`` and ``python -m modal_data`` run this module with
``sys.argv[0]`` set to their own name, and it offers the commands that name used to have."""

import sys

from brm.__main__ import main

SHIM_COMMANDS = {"python -m brm_dyn": ("freefree", "simulate", "sweep", "frf"), "python -m modal_data": ("export",)}

if __name__ == "__main__":
    sys.exit(main(prog=sys.argv[0], commands=SHIM_COMMANDS[sys.argv[0]]))
