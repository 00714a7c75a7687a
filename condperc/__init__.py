"""condperc: conductive percolation in ordered nanowire arrays.

condperc simulates how an ordered array of nanowires clumps while the
alumina template around it is etched away, and what that does to the
array's conductance between two electrodes on opposite edges.  It follows
J. L. Silverberg, "A Model for Conductive Percolation in Ordered Nanowire
Arrays" (2008), arXiv:0810.3048, and corrects its numerical slips.

The concepts, in the order data flows through them:

Parameters
    :class:`Params`, :func:`preset`, :func:`load_params`, :func:`save_params`
Contact histories (the plain data every analysis consumes)
    :class:`ContactHistory`, :class:`Contacts`
Circuits (:mod:`condperc.circuit`, loaded on first use)
    resistor networks from contact histories, the Kirchhoff and ngspice
    solvers, G(t), SPICE netlists
Errors
    :class:`CondpercError` and its subclasses
"""

from . import physics, units
from ._errors import (
    BackendUnavailableError,
    CondpercError,
    ConvergenceError,
    IllPosedFitError,
    InputFileError,
    NetlistError,
    ParameterError,
)
from ._history import ContactHistory, Contacts
from ._params import MATERIALS, PRESETS, Material, Params, load_params, preset, save_params
from ._version import __version__

__all__ = [
    "MATERIALS",
    "PRESETS",
    "BackendUnavailableError",
    "CondpercError",
    "ContactHistory",
    "Contacts",
    "ConvergenceError",
    "IllPosedFitError",
    "InputFileError",
    "Material",
    "NetlistError",
    "ParameterError",
    "Params",
    "__version__",
    "circuit",
    "load_params",
    "physics",
    "preset",
    "save_params",
    "units",
]


def __getattr__(name):
    # PEP 562: subpackages with heavy imports (numba, sparse solvers) load on first use
    if name == "circuit":
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
