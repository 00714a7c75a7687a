"""The virtual etch-conductance experiment: an ensemble of etch runs.

Each run is one task (:func:`run_one`): simulate the etch, take the
cluster statistics at every snapshot time, solve the resistor network at
every snapshot time.  Tasks are independent and seeded from
``SeedSequence(seed).spawn(runs)[k]``, so the ensemble gives the same
numbers whether it runs serially, on a local process pool or on a Dask
cluster, and whether or not it was interrupted and resumed.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence

import numpy as np

from .._errors import ParameterError
from .._params import Params
from .._record import VARIABLES, ExperimentResult, RunRecord, check_times, default_times
from .._seeds import root_seed_sequence, run_seeds
from ..mechanics import MechanicsOptions
from ..mechanics._options import resolve_options
from . import _output, _scheduler
from ._budget import check_budget
from ._task import run_one

__all__ = [
    "VARIABLES",
    "ExperimentResult",
    "RunRecord",
    "default_times",
    "run_experiment",
    "run_one",
]

def run_experiment(
    params: Params,
    *,
    runs: int,
    rng=None,
    times: Sequence[float] | None = None,
    backend: str = "kirchhoff",
    mechanics_options: MechanicsOptions | None = None,
    workers: int | None = None,
    client=None,
    out: str | os.PathLike | None = None,
    progress: bool = False,
    figures: bool = False,
    force: bool = False,
    max_memory: float | None = None,
) -> ExperimentResult:
    """Run the virtual etch-conductance experiment on an ensemble of arrays.

    Parameters
    ----------
    params : Params
        Model parameters (:func:`condperc.preset`).
    runs : int
        Number of independent etch runs.
    rng : int, SeedSequence, Generator or None
        Root seed (SPEC 7).  Run ``k`` is seeded with
        ``SeedSequence(rng).spawn(runs)[k]`` and so depends only on
        ``params``, ``rng`` and ``k``.  A Generator gives the root's entropy
        with one draw (and is advanced by it); None draws fresh entropy.
        Either way :attr:`ExperimentResult.rng` records the root, so the
        ensemble can be repeated and resumed.
    times : sequence of float, optional
        Snapshot etch times; default ``1, 2, ..., floor(t_max)``.
    backend : {"kirchhoff", "ngspice"}
        Circuit solver.
    mechanics_options : MechanicsOptions, optional
        Solver options of every run's relaxation (``simulate_etch(options=...)``;
        default ``MechanicsOptions()``).  Options other than the defaults are
        part of the experiment's identity in ``out`` and recorded in runs.nc
        (attribute ``mechanics_options``, JSON).
    workers : int, optional
        Size of a local process pool; ``None`` or 1 runs serially.
    client : dask.distributed.Client, optional
        Run the tasks on this Dask cluster instead.
    out : path, optional
        Output folder (see :mod:`condperc.experiment.output`).  Finished runs
        are checkpointed there, and calling again with the same arguments
        resumes.
    progress : bool
        Show a progress bar on stderr (the command line turns it on).
    figures : bool
        With ``out``, also draw the figures into ``out/figures`` (the
        command line turns it on; :func:`condperc.plotting.write_report`
        draws them later too).
    force : bool
        With ``out``, accept fewer ``runs`` than the folder's experiment
        has (its summary, runs.nc and figures are then rewritten from the
        first ``runs`` runs; the other runs' files stay for a later resume).
    max_memory : float, optional
        Memory limit in bytes (default
        :data:`condperc.experiment._budget.MAX_MEMORY`, 16 GiB).  The
        experiment's needs are estimated before anything runs (see
        :mod:`condperc.experiment._budget`) and refused above it, above
        :data:`~condperc.experiment._budget.MAX_STEPS` etch steps per run
        or above :data:`~condperc.experiment._budget.MAX_WIRE_STEPS` in all.
        ``workers`` above the machine's cores is lowered to their number
        (with a note on the ``condperc`` logger).

    Returns
    -------
    ExperimentResult

    Raises
    ------
    ParameterError
        For a bad ``runs``, ``times``, ``backend``, ``rng`` or ``workers``,
        or an experiment above the memory and work limits.
    CondpercError
        If ``out`` holds another experiment or files that are not condperc's.
    BackendUnavailableError
        With a ``client`` and no dask.distributed installed.

    See Also
    --------
    run_one : One run of the ensemble.
    condperc.experiment.run_sweep : One experiment per point of a grid.
    condperc.plotting.load_result : Reads an output folder back.

    Examples
    --------
    >>> import condperc as cp
    >>> params = cp.preset("paper", rows=6, cols=6, boundary="free", t_max=3)
    >>> res = cp.run_experiment(params, runs=3, rng=1)
    >>> res.dataset.sizes["run"], list(res.summary["t"])
    (3, [1.0, 2.0, 3.0])
    """
    if not isinstance(params, Params):
        raise ParameterError(f"params: expected condperc.Params, got {type(params).__name__}")
    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or runs < 1:
        raise ParameterError(f"runs: must be a positive integer, got {runs!r}")
    if backend not in ("kirchhoff", "ngspice"):
        raise ParameterError(f"backend: must be kirchhoff or ngspice, got {backend!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise ParameterError(f"workers: must be a positive integer, got {workers!r}")
    if out is not None and not str(out).strip():
        raise ParameterError("out: an empty folder name; give a folder (or None for no files)")
    if params.boundary == "periodic":
        raise ParameterError("boundary: a periodic array has no electrodes; the experiment "
                             "needs 'rigid' or 'free'")
    times = check_times(times, params)
    mechanics_options = resolve_options(mechanics_options, "mechanics_options")
    cores = os.cpu_count() or 1
    if workers is not None and workers > cores and client is None:
        logging.getLogger("condperc").warning(
            "workers: %d is more than the %d cores of this machine; using %d",
            workers, cores, cores)
        workers = cores
    check_budget(params, int(runs), len(times), workers, max_memory=max_memory)
    root = root_seed_sequence(rng)
    seeds = run_seeds(root, int(runs))

    store = (_output.RunStore.open(out, params, root, times, int(runs), backend, force=force,
                                   mechanics_options=mechanics_options) if out else None)
    try:
        return _ensemble(params, seeds, times, int(runs), root, store, backend=backend,
                         workers=workers, client=client, progress=progress, figures=figures,
                         mechanics_options=mechanics_options)
    finally:
        if store:
            store.close()  # the folder's lock


def _ensemble(params, seeds, times, runs, root, store, *, backend, workers, client, progress,
              figures, mechanics_options) -> ExperimentResult:
    """Run the runs not yet in ``store`` (None: no folder) and assemble the result."""
    done = store.finished() if store else {}
    todo = [k for k in range(runs) if k not in done]
    records: dict[int, dict[str, np.ndarray]] = dict(done)
    timings: list[dict[str, float]] = []
    example = None
    # etch checkpoints in the output folder, for the local modes (Dask workers
    # need not share a file system)
    ckpt = ({k: str(store.etch_checkpoint_path(k)) for k in todo}
            if store and client is None else {})
    if ckpt:
        store.discard_bad_etch_checkpoints(todo, params)
    for rec in _scheduler.execute(params, seeds, times, todo, backend=backend,
                                  workers=workers, client=client, progress=progress,
                                  total=int(runs), initial=len(done), checkpoints=ckpt,
                                  mechanics_options=mechanics_options):
        if store:
            store.save_run(rec)
        records[rec.k] = rec.values
        timings.append(rec.timings)
        if rec.k == 0:
            example = rec.run
    if example is None and store:
        example = store.load_run(0)

    dataset = _output.make_dataset(records, params, root, times, backend, mechanics_options)
    summary = _output.make_summary(dataset, params)
    mean_timings = ({key: float(np.mean([t[key] for t in timings])) for key in timings[0]}
                    if timings else {})
    result = ExperimentResult(params, int(root.entropy), times, dataset, summary,
                              mean_timings, store.path if store else None, example)
    if store:
        store.finalize(result, figures=figures)
    return result
