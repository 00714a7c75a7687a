"""condperc: conductive percolation in ordered nanowire arrays.

condperc simulates how an ordered array of nanowires clumps while the
alumina template around it is etched away, and what that does to the
array's conductance between two electrodes on opposite edges.  It follows
J. L. Silverberg, "A Model for Conductive Percolation in Ordered Nanowire
Arrays" (2008), arXiv:0810.3048, and corrects its numerical slips.

The concepts, in the order data flows through them:

Parameters
    :class:`Params`, :func:`preset`, :func:`load_params`, :func:`save_params`;
    the closed-form physics in :mod:`condperc.physics` (mechanics) and
    :mod:`condperc.conduction` (junctions and wires), units in
    :mod:`condperc.units`
Contact histories (the plain data every analysis consumes)
    :class:`ContactHistory`, :class:`Contacts`
Mechanics (etch-driven clumping, :mod:`condperc.mechanics`)
    :func:`simulate_etch` -> :class:`EtchRun`, :func:`load_run`; pictures of
    the array in :mod:`condperc.plotting`
Percolation analysis (:mod:`condperc.percolation`)
    :func:`cluster_stats` / :class:`ClusterStats` for one contact graph;
    ``percolation.history_stats`` over a whole history in one pass;
    ``percolation.random_bond_history`` for validation
Fits and scaling (:mod:`condperc.scaling`)
    onset fits P ∝ (t - t_c)^x, β and γ fits, the scaling relations,
    finite-size scaling by data collapse
Circuits (:mod:`condperc.circuit`)
    resistor networks from contact graphs, the sparse Kirchhoff solver,
    the ngspice backend, SPICE netlists in and out
The experiment (:mod:`condperc.experiment`)
    :func:`run_experiment` -> :class:`ExperimentResult`: ensembles on a
    process pool or a Dask cluster, checkpoints and resume, figures;
    parameter sweeps
The paper
    :mod:`condperc.audit` (its arithmetic), :mod:`condperc.study` (its
    numerical study beside the exact values)
Lab curves (:mod:`condperc.labdata`)
    read a measured I–t curve, fit the model's time scale, offset and
    current scale to it, or predict it from an etch rate
Errors
    :class:`CondpercError` and its subclasses (one line at the command
    line, exit status 2)
"""

from . import (
    circuit,
    conduction,
    experiment,
    labdata,
    mechanics,
    percolation,
    physics,
    scaling,
    units,
)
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
from .experiment import ExperimentResult, run_experiment
from .mechanics import EtchRun, load_run, simulate_etch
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
    "EtchRun",
    "ExperimentResult",
    "IllPosedFitError",
    "InputFileError",
    "Material",
    "NetlistError",
    "ParameterError",
    "Params",
    "__version__",
    "circuit",
    "cluster_stats",
    "conduction",
    "experiment",
    "labdata",
    "load_params",
    "load_run",
    "mechanics",
    "percolation",
    "physics",
    "preset",
    "run_experiment",
    "save_params",
    "scaling",
    "simulate_etch",
    "units",
]
