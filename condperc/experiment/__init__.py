"""The virtual etch-conductance experiment: ensembles of etch runs.

:func:`run_experiment` runs an ensemble (serially, on a process pool or a
Dask cluster), checkpoints it in an output folder, and returns an
:class:`ExperimentResult` with an xarray ``dataset`` over (run, t) and a
pandas ``summary`` per etch time.
"""

from .._record import VARIABLES, ExperimentResult, RunRecord, default_times
from ._engine import run_experiment
from ._output import ProportionInterval, wilson_interval
from ._sweep import run_sweep, sweep_points
from ._task import run_one

__all__ = [
           "VARIABLES",
           "ExperimentResult",
           "ProportionInterval",
           "RunRecord",
           "default_times",
           "run_experiment",
           "run_one",
           "run_sweep",
           "sweep_points",
           "wilson_interval",
]
