"""The modal file format: the one contract between the FE stage and the dynamics, and the facts
both sides share (the thesis's numbers in ``thesis``, rigid-body math in ``rigid_body``, the error
vocabulary in ``errors``, the CLI contract in ``cli``).

Write/read: :func:`write_modal_set`, :func:`read_modal_set`; all findings without raising:
``modal_data.validate.validate(path)`` (not re-exported: the name would hide the submodule).
The public API is :data:`__all__`.
"""

from modal_data.collection import read_collection, write_collection
from brm_kernel.errors import ComputationError, InputError, ModalDataError
from modal_data.export import write_vtu
from modal_data.io import read_modal_set, write_modal_set
from modal_data.mac import (PAIR_RTOL, apply_mode_sign_rule, degenerate_groups, distinct_frequencies,
                            effective_mass_fraction, fix_mode_signs, mac, mode_signs)
from modal_data.modal_set import DOF_NAMES, SCHEMA_NAME, SCHEMA_VERSION, Coupling, ModalSet, ModeShapes
from modal_data.validate import Finding

__all__ = [
    "DOF_NAMES", "PAIR_RTOL", "SCHEMA_NAME", "SCHEMA_VERSION", "Coupling", "ModalSet", "ModeShapes",
    "ComputationError", "Finding", "InputError", "ModalDataError", "apply_mode_sign_rule", "degenerate_groups",
    "distinct_frequencies", "effective_mass_fraction", "fix_mode_signs", "mac", "mode_signs", "read_collection", "read_modal_set", "write_collection",
    "write_modal_set", "write_vtu",
]
