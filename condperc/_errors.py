"""The one exception family of condperc.

Every error that condperc raises on purpose is a :class:`CondpercError`, and
also the built-in exception a Python user would catch for it: an argument or
a file that is wrong is a :class:`ValueError`, a file that cannot be written
an :class:`OSError`, a solver that did not converge a :class:`RuntimeError`,
a missing optional backend an :class:`ImportError`.  The command line prints
any of them as one line and exits with status 2.

Examples
--------
>>> import condperc as cp
>>> issubclass(cp.BackendUnavailableError, ImportError)
True
>>> issubclass(cp.ConvergenceError, RuntimeError)
True
"""

__all__ = [
    "BackendUnavailableError",
    "CondpercError",
    "ConvergenceError",
    "IllPosedFitError",
    "InputFileError",
    "NetlistError",
    "OutputFileError",
    "ParameterError",
]


class CondpercError(ValueError):
    """Base class of every error condperc raises on purpose.

    See Also
    --------
    ParameterError, InputFileError, ConvergenceError, BackendUnavailableError : Its members.

    Examples
    --------
    >>> import condperc as cp
    >>> try:
    ...     cp.preset("paper", rows=0)
    ... except cp.CondpercError as exc:
    ...     print(exc)  # doctest: +ELLIPSIS
    rows: ...
    """


class ParameterError(CondpercError):
    """A model parameter is unknown, of the wrong type or unit, or out of range.

    See Also
    --------
    CondpercError : The family; docs/api-conventions.md lists every member and its built-in base.

    Examples
    --------
    >>> import condperc as cp
    >>> try:
    ...     cp.preset("paper", radius="20 kg")
    ... except cp.ParameterError as exc:
    ...     print(type(exc).__name__, isinstance(exc, ValueError))
    ParameterError True
    """


class InputFileError(CondpercError):
    """A file that condperc reads is missing, unreadable or malformed.

    See Also
    --------
    CondpercError : The family; docs/api-conventions.md lists every member and its built-in base.

    Examples
    --------
    >>> import condperc as cp
    >>> try:
    ...     cp.load_params("no-such-file.toml")
    ... except cp.InputFileError as exc:
    ...     print(str(exc).split(":")[0])
    no-such-file.toml
    """


class OutputFileError(InputFileError, OSError):
    """A file condperc writes cannot be written: a missing or read-only folder, a full disk.

    Also an :class:`OSError` (``strerror`` is the reason, ``filename`` the
    path), so that code which catches OSError around a write still does.

    See Also
    --------
    CondpercError : The family; docs/api-conventions.md lists every member and its built-in base.

    Examples
    --------
    >>> import condperc as cp
    >>> issubclass(cp._errors.OutputFileError, (cp.InputFileError, OSError))
    True
    """

    def __init__(self, path, reason: str, errno: int | None = None):
        OSError.__init__(self, errno, reason, str(path))
        self.message = f"{path}: cannot write ({reason})"

    def __str__(self) -> str:
        return self.message


class NetlistError(InputFileError):
    """A SPICE deck is malformed or asks for something condperc refuses to run.

    See Also
    --------
    CondpercError : The family; docs/api-conventions.md lists every member and its built-in base.

    Examples
    --------
    >>> import condperc as cp
    >>> issubclass(cp.NetlistError, cp.InputFileError)
    True
    """


class ConvergenceError(CondpercError, RuntimeError):
    """A numerical method did not reach its tolerance.

    Also a :class:`RuntimeError` (the numbers were fine, the method failed);
    still a :class:`ValueError` through :class:`CondpercError` in this
    release, for code that caught it as one.

    See Also
    --------
    CondpercError : The family; docs/api-conventions.md lists every member and its built-in base.

    Examples
    --------
    >>> import condperc as cp
    >>> isinstance(cp.ConvergenceError("no convergence"), RuntimeError)
    True
    """


class BackendUnavailableError(CondpercError, ImportError):
    """An optional backend (ngspice, PySpice, dask, pyamg) is not installed.

    Also an :class:`ImportError`, so ``except ImportError`` around an
    optional backend catches it.

    See Also
    --------
    CondpercError : The family; docs/api-conventions.md lists every member and its built-in base.

    Examples
    --------
    >>> import condperc as cp
    >>> try:
    ...     raise cp.BackendUnavailableError("PySpice is not installed")
    ... except ImportError as exc:
    ...     print(exc)
    PySpice is not installed
    """

    def __init__(self, *args, **kwargs):
        ImportError.__init__(self, *args, **kwargs)


class IllPosedFitError(CondpercError):
    """A fit cannot be made from the data given (too few points, no onset...).

    See Also
    --------
    CondpercError : The family; docs/api-conventions.md lists every member and its built-in base.

    Examples
    --------
    >>> import numpy as np
    >>> import condperc as cp
    >>> try:
    ...     cp.scaling.fit_onset([1.0, 2.0], [0.0, 0.0])
    ... except cp.IllPosedFitError as exc:
    ...     print(type(exc).__name__)
    IllPosedFitError
    """
