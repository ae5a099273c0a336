"""In-house finite elements for the BRM telescopes: meshes, elements, assembly, the
cantilever attachment at point A and the fixed-interface modes with their Eq 12–13 coupling.

The public API is :data:`__all__` (re-exported here); modules are documented at their tops.
This package writes modal sets through ``modal_data`` and never imports ``brm_dyn``.
"""

from fem.attachment import BaseRegion, SidePatch, region_from_config
from fem.body import HollowCylinder, preset, receiver, transmitter
from fem.errors import CalculiXError, FEInputError, SolverError
from fem.modal_export import as_modal_set
from fem.model import (FAMILIES, ElementFamily, FEModel, assemble_model, build_mesh, build_model, family_names,
                       register_family, unregister_family)
from fem.modes import CantileverModes, cantilever_modes

__all__ = [
    "FAMILIES", "BaseRegion", "CalculiXError", "CantileverModes", "ElementFamily", "FEInputError", "FEModel",
    "HollowCylinder", "SidePatch", "SolverError", "as_modal_set", "assemble_model", "build_mesh", "build_model",
    "cantilever_modes", "family_names", "preset", "receiver", "region_from_config", "register_family",
    "transmitter", "unregister_family",
]
