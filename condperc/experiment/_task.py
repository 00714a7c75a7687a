"""One run of the ensemble, the task that the scheduler ships to a worker.

A module-level function, so that process pools and Dask can pickle it.
"""

from __future__ import annotations

import time

import numpy as np

from .._deprecation import warn_deprecated
from .._errors import ConvergenceError, ParameterError
from .._params import Params
from .._record import RunRecord, check_times, size_fractions, step_grid
from .._seeds import as_seed_sequence, circuit_seed
from ..circuit import conductance_history
from ..mechanics import MechanicsOptions, simulate_etch
from ..percolation import history_stats

__all__ = ["CHECKPOINT_INTERVAL", "run_one"]

#: Seconds between the checkpoints of a run's etch (an etch that ends sooner
#: never writes one).
CHECKPOINT_INTERVAL = 600.0

#: The positional order of the deprecated call form ``run_one(params, seed, times, k, ...)``.
_OLD_POSITIONAL = ("rng", "times", "k", "backend", "progress", "checkpoint")

_NOT_GIVEN = object()


def run_one(params: Params, *args, k=None, rng=None, times=None, backend: str = "kirchhoff",
            mechanics_options: MechanicsOptions | None = None, progress: bool = False,
            checkpoint: str | None = None, seed=_NOT_GIVEN) -> RunRecord:
    """Run ``k`` of an ensemble: etch, cluster statistics and conductance at ``times``.

    Parameters
    ----------
    params : Params
        Model parameters.
    k : int
        Index of the run in its ensemble (recorded in the result).
    rng : int, SeedSequence or Generator
        The run's own seed (SPEC 7).  In an ensemble of root ``r`` run ``k``
        gets ``SeedSequence(r).spawn(runs)[k]``; the mechanics draws from it
        and the contact resistances from an independent child of it.
    times : sequence of float, optional
        Snapshot etch times; default ``1, 2, ..., floor(t_max)``.
    backend : {"kirchhoff", "ngspice"}
        Circuit solver.
    mechanics_options : MechanicsOptions, optional
        The relaxation's solver options (``simulate_etch(options=...)``);
        default ``MechanicsOptions()``.
    progress : bool
        Show the etch's own progress bar (over its steps) on stderr.
    checkpoint : str, optional
        File of the etch's state (``simulate_etch(checkpoint=...)``), so
        that an etch of hours resumes where it was interrupted.
    seed : int or SeedSequence
        Deprecated alias of ``rng``.

    Returns
    -------
    RunRecord
        The run's values at every time, its :class:`~condperc.EtchRun` and
        the wall time of each stage.

    Raises
    ------
    ParameterError
        For a missing or negative ``k``, bad ``times`` or a bad ``rng``.
    ConvergenceError
        If a relaxation of the etch fails; the message starts with ``run k:``.

    See Also
    --------
    run_experiment : The ensemble of such runs, with its output folder.

    Examples
    --------
    >>> import condperc as cp
    >>> rec = cp.experiment.run_one(cp.preset("paper", rows=4, cols=4, t_max=2),
    ...                             k=0, rng=1, times=[1, 2])
    >>> rec.k, rec.values["spans"].shape, rec.values["conductance_S"].shape
    (0, (2,), (2,))
    """
    if args:
        if len(args) > len(_OLD_POSITIONAL):
            raise TypeError(f"run_one() takes at most {len(_OLD_POSITIONAL) + 1} positional "
                            f"arguments ({len(args) + 1} given)")
        warn_deprecated("run_one(params, seed, times, k, ...) with positional options",
                        "run_one(params, k=..., rng=..., times=...)")
        given = dict(zip(_OLD_POSITIONAL, args, strict=False))
        rng = given.get("rng", rng)
        times = given.get("times", times)
        k = given.get("k", k)
        backend = given.get("backend", backend)
        progress = given.get("progress", progress)
        checkpoint = given.get("checkpoint", checkpoint)
    if seed is not _NOT_GIVEN:
        warn_deprecated("run_one(seed=...)", "run_one(rng=...)")
        rng = seed
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
        raise ParameterError(f"k: must be a non-negative run index, got {k!r}")
    times = check_times(times, params)
    seq = as_seed_sequence(rng)
    t0 = time.perf_counter()
    try:
        run = simulate_etch(params, rng=np.random.default_rng(seq), times=times,
                            options=mechanics_options, progress=progress,
                            checkpoint=checkpoint, checkpoint_interval=CHECKPOINT_INTERVAL)
    except ConvergenceError as exc:  # which run of an ensemble failed
        raise ConvergenceError(f"run {int(k)}: {exc}") from None
    t1 = time.perf_counter()
    stats = history_stats(run, times)
    t2 = time.perf_counter()
    # G at every etch step (the snapshots among them): one curve, one draw of the
    # contact resistances
    steps = step_grid(params, times)
    g_steps = np.asarray(conductance_history(
        run, times=steps, params=params, backend=backend,
        rng=np.random.default_rng(circuit_seed(seq))).conductance, dtype=float)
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
    return RunRecord(int(k), values, run, dict(mechanics=t1 - t0, statistics=t2 - t1,
                                               circuits=t3 - t2))
