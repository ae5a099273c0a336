"""``python -m brm_dyn {freefree,simulate,sweep} …``: a shim onto ``python -m brm`` (the commands
live in the application package, ``brm/cli/``). The library names the application by string, at
run time only: brm_dyn imports nothing above itself."""

import runpy
import sys

if __name__ == "__main__":
    sys.argv[0] = "python -m brm_dyn"
    runpy.run_module("brm.shim", run_name="__main__")
