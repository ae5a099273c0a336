"""The modal file format: the one contract between the FE stage and the dynamics."""

from modal_data.modal_set import DOF_NAMES, SCHEMA_NAME, SCHEMA_VERSION, Coupling, ModalSet, ModeShapes

__all__ = ["DOF_NAMES", "SCHEMA_NAME", "SCHEMA_VERSION", "Coupling", "ModalSet", "ModeShapes"]
