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
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import ParameterError
from .._params import Params
from ._seeds import circuit_seed, root_seed_sequence, run_seeds

__all__ = [
    "VARIABLES",
    "ExperimentResult",
    "RunRecord",
    "default_times",
    "run_experiment",
    "run_one",
]

#: Per-run, per-time variables of an experiment, with their units and meaning.
VARIABLES = {
    "spans": ("", "1 if a cluster connects the first and the last column"),
    "spans_vertical": ("", "1 if a cluster connects the first and the last row"),
    "p_contact": ("", "fraction of nearest-neighbour pairs in contact"),
    "mean_size": ("wires", "mean size of the non-spanning clusters, sum s^2 / sum s"),
    "largest": ("wires", "size of the largest cluster"),
    "n_clusters": ("", "number of clusters, isolated wires included"),
    "strength": ("", "fraction of wires in spanning clusters"),
    "n_contacts": ("", "number of contacts present"),
    "conductance_S": ("S", "conductance between the electrodes"),
    "current_A": ("A", "current at the bias voltage, I = V G"),
}

#: Per-run variables at every etch step: dims (run, t_step), the steps of
#: :func:`step_grid`.
STEP_VARIABLES = {
    "conductance_steps_S": ("S", "conductance between the electrodes at every etch step dt "
                                 "and snapshot"),
}


def step_grid(params: Params, times: np.ndarray) -> np.ndarray:
    """Every etch step ``dt`` up to the last snapshot, and the snapshots: coordinate t_step."""
    from ..circuit import etch_steps

    return etch_steps(params.dt, times)


#: Per-run, per-time, per-size-bin variables: dims (run, t, size_bin).
SIZE_VARIABLES = {
    "size_fraction": ("1", "fraction of wires in clusters whose size s has "
                           "floor(log2 s) = size_bin (bin 0: single wires, 1: 2-3, 2: 4-7, ...)"),
}


def size_bins(n_wires: int) -> int:
    """Number of log2 cluster-size bins for an array of ``n_wires``."""
    return int(np.floor(np.log2(n_wires))) + 1


def size_fractions(stats, n_wires: int) -> np.ndarray:
    """(T, bins) fraction of wires in clusters of each log2 size bin."""
    nb = size_bins(n_wires)
    out = np.zeros((len(stats.times), nb))
    for k in range(len(stats.times)):
        sizes, counts = stats.cluster_sizes(k)
        b = np.floor(np.log2(sizes)).astype(np.int64)
        np.add.at(out[k], b, sizes * counts)
    return out / n_wires


def default_times(params: Params) -> np.ndarray:
    """Every integer etch time from 1 to ``t_max`` (the paper's 1..13)."""
    return np.arange(1.0, math.floor(params.t_max) + 1.0)


def check_times(times, params: Params) -> np.ndarray:
    """Validate snapshot times: finite, increasing, within (0, t_max]."""
    if times is None:
        return default_times(params)
    try:
        t = np.asarray(times, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ParameterError(f"times: expected numbers, got {times!r}") from None
    if t.size == 0:
        raise ParameterError("times: at least one snapshot time is needed")
    if not np.all(np.isfinite(t)):
        raise ParameterError("times: must be finite")
    if np.any(np.diff(t) <= 0):
        raise ParameterError("times: must be strictly increasing")
    if t[0] <= 0 or t[-1] > params.t_max:
        raise ParameterError(f"times: must lie in (0, t_max = {params.t_max:g}]")
    return t


@dataclass(frozen=True)
class RunRecord:
    """What one run of the ensemble produced.

    Attributes
    ----------
    k : int
        Index of the run in the ensemble.
    values : dict of str to ndarray
        Each of :data:`VARIABLES`, one value per snapshot time.
    run : EtchRun
        The contact history and tip snapshots.
    timings : dict of str to float
        Wall time of the mechanics, the statistics and the circuits (s).
    """

    k: int
    values: dict[str, np.ndarray]
    run: Any
    timings: dict[str, float]


#: Seconds between the checkpoints of a run's etch (an etch that ends sooner
#: never writes one).
CHECKPOINT_INTERVAL = 600.0


def run_one(params: Params, seed: np.random.SeedSequence, times: np.ndarray, k: int,
            backend: str = "kirchhoff", progress: bool = False,
            checkpoint: str | None = None) -> RunRecord:
    """Run ``k`` of an ensemble: etch, statistics and conductance at ``times``.

    A module-level function, so process pools and Dask can ship it.
    ``progress``: show the etch's own progress bar (over its steps).
    ``checkpoint``: file of the etch's state (``simulate_etch(checkpoint=...)``),
    so that an etch of hours resumes where it was interrupted.
    """
    import time

    from ..circuit import conductance_history
    from ..mechanics import simulate_etch
    from ..percolation import history_stats

    t0 = time.perf_counter()
    run = simulate_etch(params, rng=np.random.default_rng(seed), times=times,
                        progress=progress, checkpoint=checkpoint,
                        checkpoint_interval=CHECKPOINT_INTERVAL)
    t1 = time.perf_counter()
    stats = history_stats(run, times)
    t2 = time.perf_counter()
    # G at every etch step (the snapshots among them): one curve, one draw of the
    # contact resistances
    steps = step_grid(params, times)
    g_steps = np.asarray(conductance_history(
        run, times=steps, params=params, backend=backend,
        rng=np.random.default_rng(circuit_seed(seed))).conductance, dtype=float)
    conductance = g_steps[np.searchsorted(steps, times)]
    t3 = time.perf_counter()
    values = {
        "spans": np.asarray(stats.spans, dtype=np.int8),
        "spans_vertical": np.asarray(stats.spans_vertical, dtype=np.int8),
        "p_contact": np.asarray(stats.p_contact, dtype=float),
        "mean_size": np.asarray(stats.mean_size, dtype=float),
        "largest": np.asarray(stats.largest, dtype=np.int64),
        "n_clusters": np.asarray(stats.n_clusters, dtype=np.int64),
        "strength": np.asarray(stats.strength, dtype=float),
        "n_contacts": np.asarray(stats.n_contacts, dtype=np.int64),
        "conductance_S": conductance,
        "current_A": params.bias_voltage * conductance,
        "size_fraction": size_fractions(stats, params.n_wires),
        "conductance_steps_S": g_steps,
    }
    return RunRecord(k, values, run, dict(mechanics=t1 - t0, statistics=t2 - t1,
                                          circuits=t3 - t2))


@dataclass(frozen=True)
class ExperimentResult:
    """The outcome of :func:`run_experiment`.

    Attributes
    ----------
    params : Params
    seed : int
        Entropy of the root ``SeedSequence``: ``run_experiment(params,
        runs=..., rng=seed)`` gives the same result again.
    times : ndarray
        Snapshot etch times.
    dataset : xarray.Dataset
        Every variable of :data:`VARIABLES` over dims ``run`` and ``t``.
    summary : pandas.DataFrame
        One row per time: spanning probability with its 95 % Wilson interval,
        means and standard deviations across runs.
    timings : dict of str to float
        Mean wall time per run of each stage (s).
    out : Path or None
        Output folder, if one was written.
    example_run : EtchRun or None
        Run 0 of the ensemble (for the snapshot figures and the GIF).
    """

    params: Params
    seed: int
    times: np.ndarray
    dataset: Any
    summary: Any
    timings: dict[str, float]
    out: Path | None = None
    example_run: Any = None

    def __repr__(self) -> str:
        """One line: ensemble, array, times, seed, the last P_span and mean G."""
        from ..units import format_si

        p = self.params
        t = np.asarray(self.times)
        s = self.summary
        tail = (f", P_span({t[-1]:g}) = {float(s['p_span'].iloc[-1]):.2f}, "
                f"mean G = {format_si(float(s['conductance_mean_S'].iloc[-1]), 'S', 3)}"
                if len(s) else "")
        out = f", out={str(self.out)!r}" if self.out is not None else ""
        return (f"ExperimentResult({self.dataset.sizes['run']} runs of {p.rows}x{p.cols} "
                f"{p.boundary}, t = {t[0]:g}..{t[-1]:g}, seed {self.seed}{tail}{out})")

    def to_dataframe(self):
        """Every per-run variable as a :class:`pandas.DataFrame` indexed by (run, t)."""
        return self.dataset[list(VARIABLES)].to_dataframe()

    def to_xarray(self):
        """The :attr:`dataset` (every variable over run and t)."""
        return self.dataset


def run_experiment(
    params: Params,
    *,
    runs: int,
    rng=None,
    times: Sequence[float] | None = None,
    backend: str = "kirchhoff",
    workers: int | None = None,
    client=None,
    out: str | os.PathLike | None = None,
    progress: bool = True,
    figures: bool = True,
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
    rng : int, SeedSequence or None
        Root seed.  Run ``k`` is seeded with ``SeedSequence(rng).spawn(runs)[k]``
        and so depends only on ``params``, ``rng`` and ``k``.
    times : sequence of float, optional
        Snapshot etch times; default ``1, 2, ..., floor(t_max)``.
    backend : {"kirchhoff", "ngspice"}
        Circuit solver.
    workers : int, optional
        Size of a local process pool; ``None`` or 1 runs serially.
    client : dask.distributed.Client, optional
        Run the tasks on this Dask cluster instead.
    out : path, optional
        Output folder (see :mod:`condperc.experiment.output`).  Finished runs
        are checkpointed there, and calling again with the same arguments
        resumes.
    progress : bool
        Show a progress bar on stderr.
    figures : bool
        With ``out``, also draw the figures.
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
        For a bad ``runs``, ``times``, ``backend`` or ``workers``.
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
    cores = os.cpu_count() or 1
    if workers is not None and workers > cores and client is None:
        logging.getLogger("condperc").warning(
            "workers: %d is more than the %d cores of this machine; using %d",
            workers, cores, cores)
        workers = cores
    from ._budget import check_budget

    check_budget(params, int(runs), len(times), workers, max_memory=max_memory)
    root = root_seed_sequence(rng)
    seeds = run_seeds(root, int(runs))

    from . import _output

    store = (_output.RunStore.open(out, params, root, times, int(runs), backend, force=force)
             if out else None)
    try:
        return _ensemble(params, seeds, times, int(runs), root, store, backend=backend,
                         workers=workers, client=client, progress=progress, figures=figures)
    finally:
        if store:
            store.close()  # the folder's lock


def _ensemble(params, seeds, times, runs, root, store, *, backend, workers, client, progress,
              figures) -> ExperimentResult:
    """Run the runs not yet in ``store`` (None: no folder) and assemble the result."""
    from . import _output, _scheduler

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
                                  total=int(runs), initial=len(done), checkpoints=ckpt):
        if store:
            store.save_run(rec)
        records[rec.k] = rec.values
        timings.append(rec.timings)
        if rec.k == 0:
            example = rec.run
    if example is None and store:
        example = store.load_run(0)

    dataset = _output.make_dataset(records, params, root, times, backend)
    summary = _output.make_summary(dataset, params)
    mean_timings = ({key: float(np.mean([t[key] for t in timings])) for key in timings[0]}
                    if timings else {})
    result = ExperimentResult(params, int(root.entropy), times, dataset, summary,
                              mean_timings, store.path if store else None, example)
    if store:
        store.finalize(result, figures=figures)
    return result
