"""The test run's shared fixtures, built once per run (session scope where they are read-only):
modal sets without fem (``tests.fixtures.modal_sets``) and FE-like truss sets
(``tests.fixtures.trusses``) and the thesis control study (``tests.fixtures.studies``), available to
every test directory."""

from tests.fixtures.modal_sets import fe_set, make_fe_set, thesis_sets, written_fe_set  # noqa: F401
from tests.fixtures.trusses import truss_layout, truss_sets, trusses  # noqa: F401
from tests.fixtures.studies import thesis_control_study  # noqa: F401
