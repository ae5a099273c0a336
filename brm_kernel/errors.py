"""The project's error vocabulary (modal_data is the package every other one may import, so the
shared form lives here), and the modal file format's own input error.

Two families, told apart by what went wrong:

- :class:`InputError` (a ``ValueError``): the input is wrong. Its message is one line naming the
  field, the value and the allowed range in the one form of :func:`not_allowed`; a command line
  exits 2. Every subclass checks and builds that form the same way, ``E.require(ok, name, value,
  allowed)`` and ``E.bad_value(name, value, allowed)``, or :func:`check` with the class as an
  argument. Each package has one subclass and its helper is that one check:
  ``modal_data`` :class:`ModalDataError` / :func:`require`, ``fem`` ``FEInputError`` /
  ``fem.errors.require``, ``brm_dyn`` ``BrmDynError`` (one subclass per topic) /
  ``brm_dyn.errors.check`` (= :func:`check`), ``brm.report`` ``ConfigError`` (options and TOML
  keys), ``brm.cli`` ``BadInput`` (command-line values).
- :class:`ComputationError` (a ``RuntimeError``): the input was accepted, but a computation or an
  external program failed: ``fem.errors.SolverError`` (a factorization or eigen-solve, e.g.
  PARDISO), ``fem.errors.CalculiXError`` (``ccx``), ``brm_dyn.errors.IntegrationError``
  (``solve_ivp``). Not the user's fault, so never reported as bad input.
"""


class InputError(ValueError):
    """Base of every bad-input error of the project (the message names field, value, range)."""

    @classmethod
    def bad_value(cls, name: str, value, allowed: str) -> "InputError":
        """The error for ``name = value``, worded by :func:`not_allowed`."""
        return cls(not_allowed(name, value, allowed))

    @classmethod
    def require(cls, ok: bool, name: str, value, allowed: str) -> None:
        """Raise :meth:`bad_value` unless ``ok``; ``allowed`` describes the valid range in words."""
        if not ok:
            raise cls.bad_value(name, value, allowed)


class ComputationError(RuntimeError):
    """Base of every run-time failure on accepted input (a solver, integrator or external program)."""


def not_allowed(name: str, value, allowed: str) -> str:
    """The one wording of a bad value: ``name = value is not allowed; allowed: allowed``.

    >>> not_allowed("n_modes", 3, "an integer 5 <= N <= 50")
    'n_modes = 3 is not allowed; allowed: an integer 5 <= N <= 50'
    """
    return f"{name} = {value!r} is not allowed; allowed: {allowed}"


class ModalDataError(InputError):
    """A modal set that cannot be written or read: ``file`` (or None), ``key``, ``reason``.

    The message is ``file: key: reason`` (file omitted when there is none), so a user can find
    the fault without reading code; a bad value (:func:`require`) reads
    ``key = value is not allowed; allowed: …`` as everywhere else."""

    def __init__(self, key: str, reason: str, file=None):
        self.file = None if file is None else str(file)
        self.key = key
        self.reason = reason
        where = f"{self.file}: " if self.file is not None else ""
        super().__init__(f"{where}{key}: {reason}")


    @classmethod
    def bad_value(cls, name: str, value, allowed: str) -> "ModalDataError":
        """Key ``name``, reason ``value is not allowed; allowed: …``, message :func:`not_allowed`."""
        err = cls(name, f"{value!r} is not allowed; allowed: {allowed}")
        err.args = (not_allowed(name, value, allowed),)
        return err


require = ModalDataError.require  # modal_data's check: raises ModalDataError (key ``name``) unless ok


def check(ok: bool, error: type, name: str, value, allowed: str) -> None:
    """Raise ``error`` (an :class:`InputError` subclass) naming ``name``, ``value`` and the
    ``allowed`` range unless ``ok``."""
    error.require(ok, name, value, allowed)


class OutputInUseError(InputError):
    """An output directory is locked by another run: ``directory`` and the ``holder`` line."""

    def __init__(self, directory: str, holder: str):
        self.directory, self.holder = directory, holder
        super().__init__(f"{directory} is in use by {holder}; wait for that run to end or choose another "
                         "output directory")


class UnsafeOutputError(InputError):
    """An output directory this run will not write into as it stands (``path``, ``reason``): a
    file of the user's where an output link goes, a lock that is not a regular file of ours, or
    an output directory inside a generation that a later clean-up deletes."""

    def __init__(self, path, reason: str):
        self.path, self.reason = str(path), reason
        super().__init__(f"{self.path}: {reason}")
