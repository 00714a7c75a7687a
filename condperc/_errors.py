"""The one exception family of condperc.

Every error that a user can cause (a bad parameter, a malformed file, a
request that makes no sense) is a :class:`CondpercError`.  The command line
prints its message as one line and exits with status 2.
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


class ConvergenceError(CondpercError):
    """A numerical method did not reach its tolerance."""


class BackendUnavailableError(CondpercError):
    """An optional backend (ngspice, PySpice, dask) is not installed."""


class IllPosedFitError(CondpercError):
    """A fit cannot be made from the data given (too few points, no onset...)."""
