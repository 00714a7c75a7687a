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
    """Base class of every error condperc raises on purpose."""


class ParameterError(CondpercError):
    """A model parameter is unknown, of the wrong type or unit, or out of range."""


class InputFileError(CondpercError):
    """A file that condperc reads is missing, unreadable or malformed."""


class OutputFileError(InputFileError, OSError):
    """A file condperc writes cannot be written: a missing or read-only folder, a full disk.

    Also an :class:`OSError` (``strerror`` is the reason, ``filename`` the
    path), so that code which catches OSError around a write still does.
    """

    def __init__(self, path, reason: str, errno: int | None = None):
        OSError.__init__(self, errno, reason, str(path))
        self.message = f"{path}: cannot write ({reason})"

    def __str__(self) -> str:
        return self.message


class NetlistError(InputFileError):
    """A SPICE deck is malformed or asks for something condperc refuses to run."""


class ConvergenceError(CondpercError, RuntimeError):
    """A numerical method did not reach its tolerance.

    Also a :class:`RuntimeError` (the numbers were fine, the method failed);
    still a :class:`ValueError` through :class:`CondpercError` in this
    release, for code that caught it as one.
    """


class BackendUnavailableError(CondpercError, ImportError):
    """An optional backend (ngspice, PySpice, dask, pyamg) is not installed.

    Also an :class:`ImportError`, so ``except ImportError`` around an
    optional backend catches it.
    """

    def __init__(self, *args, **kwargs):
        ImportError.__init__(self, *args, **kwargs)


class IllPosedFitError(CondpercError):
    """A fit cannot be made from the data given (too few points, no onset...)."""
