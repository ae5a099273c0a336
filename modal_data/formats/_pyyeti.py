"""Lazy access to pyyeti (extra ``interop``) without its side effect on numpy.

Importing pyyeti's nastran modules calls ``np.set_printoptions(legacy="1.13")`` for the whole
process (seen with pyyeti 1.4.7); the first import here restores the options it found, so the
readers that use pyyeti leave our users' numpy printing as it was.
"""

import importlib

import numpy as np

from brm_kernel.errors import ModalDataError


def pyyeti_module(name: str):
    """``pyyeti.<name>`` (e.g. ``nastran.op4``), numpy's print options kept; a missing pyyeti
    raises :class:`ModalDataError` naming the extra to install."""
    options = np.get_printoptions()
    try:
        return importlib.import_module(f"pyyeti.{name}")
    except ImportError:
        raise ModalDataError("pyyeti", "is not installed; this reader needs it: pip install 'brm[interop]'") from None
    finally:
        np.set_printoptions(**options)
