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
Percolation analysis (:mod:`condperc.percolation`)
    :func:`cluster_stats` / :class:`ClusterStats` for one contact graph;
    ``percolation.history_stats`` over a whole history in one pass;
    ``percolation.random_bond_history`` for validation
Fits and scaling (:mod:`condperc.scaling`)
    onset fits P ∝ (t - t_c)^x, β and γ fits, the scaling relations,
    finite-size scaling by data collapse
Errors
    :class:`CondpercError` and its subclasses
"""

from . import percolation, physics, scaling, units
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
from .percolation import ClusterStats, cluster_stats

__all__ = [
    "MATERIALS",
    "PRESETS",
    "BackendUnavailableError",
    "ClusterStats",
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
    "cluster_stats",
    "load_params",
    "percolation",
    "physics",
    "preset",
    "save_params",
    "scaling",
    "units",
]
