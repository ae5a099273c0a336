"""brm_kernel.lazy: a package's re-exported names loaded on first use, listed before it."""

import subprocess
import sys


def test_lazy_names_are_listed_before_use_and_load_on_use():
    code = ("import brm_dyn, sys; assert 'Controller' in dir(brm_dyn); "
            "assert 'brm_dyn.control.laws' not in sys.modules; "
            "from brm_dyn import Controller; assert Controller.__module__ == 'brm_dyn.control.laws'")
    subprocess.run([sys.executable, "-c", code], check=True)
