"""The records of the virtual experiment: what one run and one ensemble produce.

This module sits below both the experiment that writes the records
(:mod:`condperc.experiment`) and the figures that read them
(:mod:`condperc.plotting`), so neither imports the other to share them:

- the per-run variables (:data:`VARIABLES`, :data:`SIZE_VARIABLES`) and
  the snapshot times (:func:`default_times`, :func:`check_times`);
- :class:`RunRecord` (one run) and :class:`ExperimentResult` (an ensemble);
- reading a finished output folder back: :func:`load_result` (the whole
  ensemble) and :func:`open_result_run` (one run, with the generator that
  redraws its contact resistances).

The layout of an output folder is described in
:mod:`condperc.experiment._output`, which writes it.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._checkpoints import contacts_hash, file_sha256
from ._deprecation import warn_deprecated
from ._errors import InputFileError, ParameterError
from ._params import Params, load_params, params_from_dict
from ._seeds import circuit_seed, run_seeds
from .circuit import etch_steps
from .mechanics import load_run
from .units import format_si

__all__ = [
    "MANIFEST",
    "SIZE_VARIABLES",
    "VARIABLES",
    "ExperimentResult",
    "RunRecord",
    "check_times",
    "circuit_rng",
    "default_times",
    "load_result",
    "open_result_run",
    "size_bins",
    "size_fractions",
]

#: The file of an output folder that says what experiment it holds.
MANIFEST = "manifest.json"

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
    """Every integer etch time from 1 to ``t_max`` (the paper's 1..13).

    Parameters
    ----------
    params : Params
        The model parameters; only ``t_max`` is used.

    Returns
    -------
    ndarray of float
        ``1, 2, ..., floor(params.t_max)``.

    Raises
    ------
    AttributeError
        If ``params`` has no ``t_max``.

    See Also
    --------
    run_experiment : Samples the ensemble at these times by default.

    Examples
    --------
    >>> import condperc as cp
    >>> cp.experiment.default_times(cp.preset("paper", t_max=4.5))
    array([1., 2., 3., 4.])
    """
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

    See Also
    --------
    condperc.experiment.run_one : Makes one.
    ExperimentResult : The ensemble's records together.

    Examples
    --------
    >>> import condperc as cp
    >>> rec = cp.experiment.run_one(cp.preset("paper", rows=3, cols=3, t_max=1), k=4, rng=2)
    >>> rec.k, sorted(rec.timings)
    (4, ['circuits', 'mechanics', 'statistics'])
    """

    k: int
    values: dict[str, np.ndarray]
    run: Any
    timings: dict[str, float]

    def __repr__(self) -> str:
        """One line: the run, its times and how many contacts it ends with."""
        n = self.values.get("n_contacts")
        tail = f", {int(n[-1])} contacts at the end" if n is not None and len(n) else ""
        return f"RunRecord(run {self.k}, {len(next(iter(self.values.values()), []))} times{tail})"


@dataclass(frozen=True, init=False)
class ExperimentResult:
    """The outcome of :func:`~condperc.run_experiment`: an ensemble over runs and etch times.

    Parameters
    ----------
    params : Params
        The model parameters of every run.
    rng : int
        Entropy of the ensemble's root ``SeedSequence``.
    times : array_like
        Snapshot etch times.
    dataset : xarray.Dataset
        Every variable of :data:`VARIABLES` over dims ``run`` and ``t``.
    summary : pandas.DataFrame
        One row per etch time.
    timings : dict of str to float
        Mean wall time per run of each stage (s).
    out : Path, optional
        Output folder, if one was written.
    example_run : EtchRun, optional
        Run 0 of the ensemble.
    seed : int, optional
        Deprecated alias of ``rng``.

    Attributes
    ----------
    params : Params
    rng : int
        Entropy of the root ``SeedSequence``: ``run_experiment(params,
        runs=..., rng=result.rng)`` gives the same result again.
    times : ndarray
        Snapshot etch times.
    dataset : xarray.Dataset
        Every variable of :data:`VARIABLES` over dims ``run`` and ``t``.
    summary : pandas.DataFrame
        One row per time: spanning probability with its 95 % Wilson interval,
        means and standard deviations across runs (the columns of
        ``summary.csv``).
    timings : dict of str to float
        Mean wall time per run of each stage (s).
    out : Path or None
        Output folder, if one was written.
    example_run : EtchRun or None
        Run 0 of the ensemble (for the snapshot figures and the GIF).

    Raises
    ------
    TypeError
        If ``rng`` and its deprecated alias ``seed`` are both given, or
        neither.

    See Also
    --------
    run_experiment : Makes one.
    condperc.plotting.load_result : Reads one back from its output folder.

    Examples
    --------
    >>> import condperc as cp
    >>> res = cp.run_experiment(cp.preset("paper", rows=4, cols=4, t_max=2), runs=2, rng=1)
    >>> res
    ExperimentResult(2 runs of 4x4 rigid, t = 1..2, rng 1, P_span(2) = 0.00, mean G = 0 S)
    >>> list(res.to_dataframe().index.names)
    ['run', 't']
    """

    params: Params
    rng: int
    times: np.ndarray
    dataset: Any
    summary: Any
    timings: dict[str, float]
    out: Path | None = None
    example_run: Any = None

    def __init__(self, params, rng=None, times=None, dataset=None, summary=None, timings=None,
                 out=None, example_run=None, *, seed=None):
        if seed is not None:
            if rng is not None:
                raise TypeError("ExperimentResult: give rng, not both rng and seed")
            warn_deprecated("ExperimentResult(seed=...)", "ExperimentResult(rng=...)")
            rng = seed
        if rng is None:
            raise TypeError("ExperimentResult: rng (the root seed's entropy) is required")
        values = dict(params=params, rng=rng, times=times, dataset=dataset, summary=summary,
                      timings={} if timings is None else timings, out=out,
                      example_run=example_run)
        for name, value in values.items():
            object.__setattr__(self, name, value)

    @property
    def seed(self) -> int:
        """Deprecated alias of :attr:`rng`."""
        warn_deprecated("ExperimentResult.seed", "ExperimentResult.rng")
        return self.rng

    def __repr__(self) -> str:
        """One line: ensemble, array, times, root seed, the last P_span and mean G."""
        p = self.params
        t = np.asarray(self.times)
        s = self.summary
        tail = (f", P_span({t[-1]:g}) = {float(s['p_span'].iloc[-1]):.2f}, "
                f"mean G = {format_si(float(s['conductance_mean_S'].iloc[-1]), 'S', digits=3)}"
                if len(s) else "")
        out = f", out={str(self.out)!r}" if self.out is not None else ""
        return (f"ExperimentResult({self.dataset.sizes['run']} runs of {p.rows}x{p.cols} "
                f"{p.boundary}, t = {t[0]:g}..{t[-1]:g}, rng {self.rng}{tail}{out})")

    def to_dataframe(self):
        """Every per-run variable as a :class:`pandas.DataFrame` indexed by (run, t)."""
        return self.dataset[list(VARIABLES)].to_dataframe()

    def to_xarray(self):
        """The :attr:`dataset` (every variable over run and t)."""
        return self.dataset


def circuit_rng(root_entropy: int, k: int = 0) -> np.random.Generator:
    """The generator that drew run ``k``'s contact resistances in an ensemble of this root."""
    root = np.random.SeedSequence(int(root_entropy))
    return np.random.default_rng(circuit_seed(run_seeds(root, k + 1)[k]))


def load_result(folder: str | os.PathLike):
    """An :class:`~condperc.ExperimentResult` read back from an output folder of ``condperc run``.

    Reads ``manifest.json``, ``params.toml``, ``summary.csv``, ``runs.nc``
    and, when present, run 0's contacts (``example_run``).

    Raises
    ------
    InputFileError
        If the folder is not a complete condperc result folder.

    Parameters
    ----------
    folder : str or os.PathLike
        An output folder of :func:`~condperc.run_experiment` (``out=``) or of
        ``condperc run``.

    Returns
    -------
    ExperimentResult
        Without timings (they are not stored).

    See Also
    --------
    condperc.run_experiment : Writes such a folder.
    condperc.plotting.write_report : A web page of it.

    Examples
    --------
    >>> import tempfile
    >>> import condperc as cp
    >>> out = tempfile.mkdtemp()
    >>> res = cp.run_experiment(cp.preset("paper", rows=3, cols=3, t_max=2), runs=2, rng=1, out=out)
    >>> cp.plotting.load_result(out).rng
    1
    """
    import pandas as pd  # lazy: keeps `import condperc` fast
    import xarray as xr  # lazy: keeps `import condperc` fast

    folder = Path(folder)
    if not folder.is_dir():
        raise InputFileError(f"{folder}: no such result folder")
    need = [folder / n for n in (MANIFEST, "params.toml", "summary.csv", "runs.nc")]
    missing = [p.name for p in need if not p.is_file()]
    if missing:
        raise InputFileError(f"{folder}: not a finished condperc result folder (no "
                             f"{', '.join(missing)})")
    try:
        info = json.loads(need[0].read_text(encoding="utf-8"))["identity"]
        summary = pd.read_csv(need[2])
        with xr.open_dataset(need[3]) as ds:
            dataset = ds.load()
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputFileError(f"{folder}: cannot read the result ({exc})") from None
    params = load_params(need[1])
    first = folder / "contacts" / "run-00000.npz"
    run = load_run(first) if first.is_file() else None
    return ExperimentResult(params=params, rng=int(info["seed"]),
                            times=np.asarray(info["times"], dtype=float), dataset=dataset,
                            summary=summary, timings={}, out=folder, example_run=run)


def open_result_run(folder, run: int):
    """Run ``run`` of a finished experiment folder, for re-solving or exporting it.

    Returns ``(etch_run, params, circuit_rng)``: the :class:`EtchRun`, the
    experiment's parameters, and a Generator that redraws the run's contact
    resistances exactly as the experiment drew them.
    """
    folder = Path(folder)
    manifest = folder / MANIFEST
    try:
        info = json.loads(manifest.read_text(encoding="utf-8"))["identity"]
    except FileNotFoundError:
        raise InputFileError(f"{folder}: not a condperc result folder (no {MANIFEST})") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputFileError(f"{manifest}: unreadable manifest ({exc})") from None
    if isinstance(run, bool) or not isinstance(run, int) or run < 0:
        raise ParameterError(f"run: must be a non-negative run index, got {run!r}")
    path = folder / "contacts" / f"run-{run:05d}.npz"
    if not path.exists():
        raise InputFileError(f"{folder}: has no run {run} (no {path.name})")
    stats = folder / "runs" / path.name
    recorded = contacts_hash(stats) if stats.is_file() else None
    if recorded is None or path.is_symlink() or recorded != file_sha256(path):
        raise InputFileError(f"{path}: not verified by {stats.name} (damaged, changed or "
                             "unfinished); run the experiment on the folder again to "
                             "compute it again")
    params = params_from_dict(info["params"])
    seed = np.random.SeedSequence(int(info["seed"]), spawn_key=(*info["spawn_key"], run))
    return load_run(path), params, np.random.default_rng(circuit_seed(seed))
