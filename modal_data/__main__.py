"""``python -m modal_data export …``: a shim onto ``python -m brm export`` (the command lives in the
application package, ``brm/cli/export.py``). The library names the application by string, at run
time only: modal_data imports nothing above itself."""

import runpy
import sys

if __name__ == "__main__":
    sys.argv[0] = "python -m modal_data"
    runpy.run_module("brm.shim", run_name="__main__")
