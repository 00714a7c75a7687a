"""The model's current curve, as the comparison with a lab curve needs it.

An experiment gives the ensemble's current at a few etch times (the
snapshots).  :class:`ModelCurve` holds those values and interpolates them:
the mean current Ī(t), and the spread band of single runs (10–90 % of the
runs when the per-run data are at hand, mean ± k·std otherwise).
:class:`ScaledModel` maps a model curve to lab time and current,
I(τ_lab) = a · Ī((τ_lab − t0) / τ).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import CondpercError, InputFileError, ParameterError
from .._params import load_params
from .._record import open_result_run
from ..circuit import conductance_history

__all__ = ["ModelCurve", "ScaledModel", "as_model"]

_BANDS = ("auto", "percentile", "std")


def _readonly(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


def _column(obj, name: str, where: str) -> np.ndarray:
    try:
        value = obj[name]
    except (KeyError, TypeError, IndexError, ValueError):
        value = getattr(obj, name, None)
    if value is None:
        raise InputFileError(f"{where}: no {name!r} column (a model curve needs t, "
                             "current_mean_A and current_std_A)")
    try:
        return np.asarray(value, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputFileError(f"{where}: column {name!r} is not numeric") from None


@dataclass(frozen=True, eq=False)
class ModelCurve:
    """The ensemble's current against etch time, interpolated between snapshots.

    Attributes
    ----------
    t : ndarray
        Snapshot etch times (the model's dimensionless units), increasing.
    mean_A, std_A : ndarray
        Mean and standard deviation of the current across runs (A).
    low_A, high_A : ndarray
        The spread band of single runs at each snapshot (A).
    band : str
        What the band is: ``"10-90 % of runs"`` or ``"mean ± k std"``.
    runs : int or None
        Ensemble size.
    v0 : float or None
        Exposed length per etch-time unit (m), from the parameters.
    bias_voltage : float or None
        The model's bias (V).
    source : str
        Where the curve came from.
    rows, cols : int or None
        The model array's size, from the parameters.
    etch_rate : float or None
        The parameters' etch rate (m/s), when set: one etch-time unit is
        ``v0 / etch_rate`` seconds.

    Notes
    -----
    Between snapshots the mean and the band edges are interpolated with
    PCHIP (:class:`scipy.interpolate.PchipInterpolator`), the monotone
    piecewise-cubic Hermite interpolant: it is C¹, never overshoots the
    data, stays monotone where the data are (the mean current of permanent
    contacts is non-decreasing, by Rayleigh's monotonicity law, apart from the
    slow rise of the edge wires' resistance), and stays
    exactly zero over a run of zero values, so the interpolated onset is not
    smeared below the first conducting snapshot.  Outside ``[t[0], t[-1]]``
    the curves are held at their end values (and their derivative is zero):
    before the first snapshot the current is its first value (zero when the
    first snapshot precedes the onset), after the last it stays at its last
    value.  A fit reports how many lab points fall beyond the model's range.

    See Also
    --------
    as_model : Makes one from a result, a folder or a table.
    ScaledModel : The curve on lab axes.

    Examples
    --------
    >>> from condperc import labdata
    >>> model = labdata.demo_model()
    >>> model.t[[0, -1]].tolist(), float(model.mean_A[-1]) > 0
    ([1.0, 13.0], True)
    """

    t: np.ndarray
    mean_A: np.ndarray
    std_A: np.ndarray
    low_A: np.ndarray
    high_A: np.ndarray
    band: str = "mean ± 1 std"
    runs: int | None = None
    v0: float | None = None
    bias_voltage: float | None = None
    source: str = "model"
    rows: int | None = None
    cols: int | None = None
    etch_rate: float | None = None
    _interp: tuple = field(init=False, repr=False, compare=False)

    def __repr__(self) -> str:
        """One line: the source, the etch times and the last mean current."""
        return (f"ModelCurve({self.source}, t = {self.t[0]:g}..{self.t[-1]:g}, "
                f"{self.band} band, mean I({self.t[-1]:g}) = {self.mean_A[-1]:.3g} A)")

    def to_dataframe(self):
        """The curve as a :class:`pandas.DataFrame` indexed by etch time ``t``."""
        import pandas as pd  # lazy: keeps `import condperc` fast

        return pd.DataFrame({"mean_A": self.mean_A, "std_A": self.std_A, "low_A": self.low_A,
                             "high_A": self.high_A}, index=pd.Index(self.t, name="t"))

    def __post_init__(self):
        where = self.source
        arrays = {}
        for name in ("t", "mean_A", "std_A", "low_A", "high_A"):
            a = _readonly(getattr(self, name))
            if a.ndim != 1:
                raise InputFileError(f"{where}: {name} must be one-dimensional")
            if not np.all(np.isfinite(a)):
                raise InputFileError(f"{where}: {name} has a missing or non-finite value")
            arrays[name] = a
        n = arrays["t"].size
        if any(a.size != n for a in arrays.values()):
            raise InputFileError(f"{where}: t, mean, std and band must have one length each")
        if n < 2:
            raise InputFileError(f"{where}: a model curve needs at least 2 etch times, got {n}")
        if np.any(np.diff(arrays["t"]) <= 0):
            raise InputFileError(f"{where}: etch times must be strictly increasing")
        if np.any(arrays["std_A"] < 0):
            raise InputFileError(f"{where}: a standard deviation is negative")
        if np.any(arrays["low_A"] > arrays["high_A"]):
            raise InputFileError(f"{where}: the band's low edge exceeds its high edge")
        for name, a in arrays.items():
            object.__setattr__(self, name, a)
        from scipy.interpolate import PchipInterpolator  # lazy: keeps `import condperc` fast

        t = arrays["t"]
        interp = tuple(PchipInterpolator(t, arrays[k], extrapolate=False)
                       for k in ("mean_A", "low_A", "high_A"))
        object.__setattr__(self, "_interp", (*interp, interp[0].derivative()))

    # --------------------------------------------------------------- constructors
    @classmethod
    def from_summary(cls, summary, *, low_A=None, high_A=None, band_k: float = 1.0,
                     runs: int | None = None, v0: float | None = None,
                     bias_voltage: float | None = None, source: str = "model summary",
                     band_label: str | None = None, rows: int | None = None,
                     cols: int | None = None, etch_rate: float | None = None) -> ModelCurve:
        """A model curve from a table with columns ``t``, ``current_mean_A``, ``current_std_A``.

        Parameters
        ----------
        summary : pandas.DataFrame, mapping or object
            Anything that gives those three columns by key or attribute (an
            experiment's ``summary``, a dict of arrays).
        low_A, high_A : array_like, optional
            The band; default mean ± ``band_k`` · std (the low edge clipped
            at zero when every mean is non-negative).
        band_k : float
            Width of the default band in standard deviations.
        runs, v0, bias_voltage, source, rows, cols, etch_rate
            Stored as they are (see the class attributes).
        band_label : str, optional
            What a given band is (default ``"given band"``).
        """
        if not (np.isfinite(band_k) and band_k > 0):
            raise ParameterError(f"band_k: must be a positive number, got {band_k!r}")
        t = _column(summary, "t", source)
        mean = _column(summary, "current_mean_A", source)
        std = _column(summary, "current_std_A", source)
        if runs is None:
            try:
                runs = int(np.asarray(summary["runs"]).ravel()[0])
            except (KeyError, TypeError, IndexError, ValueError):
                runs = None
        if (low_A is None) != (high_A is None):
            raise ParameterError("low_A, high_A: give both band edges or neither")
        if low_A is None:
            low = mean - band_k * std
            if mean.size and np.all(mean >= 0):
                low = np.maximum(low, 0.0)
            band = f"mean ± {band_k:g} std"
            low_A, high_A = low, mean + band_k * std
        else:
            band = band_label or "given band"
        return cls(t, mean, std, low_A, high_A, band=band, runs=runs, v0=v0,
                   bias_voltage=bias_voltage, source=source, rows=rows, cols=cols,
                   etch_rate=etch_rate or None)

    @classmethod
    def _with_dataset(cls, summary, dataset, params, *, band: str, band_k: float,
                      source: str) -> ModelCurve:
        if band not in _BANDS:
            raise ParameterError(f"band: must be one of {', '.join(_BANDS)}, got {band!r}")
        v0 = getattr(params, "v0", None)
        bias = getattr(params, "bias_voltage", None)
        have_runs = dataset is not None and "current_A" in getattr(dataset, "data_vars", {})
        if band == "percentile" and not have_runs:
            raise InputFileError(f"{source}: band='percentile' needs the per-run currents "
                                 "(runs.nc), which are not there")
        low = high = None
        if have_runs and band != "std":
            values = np.asarray(dataset["current_A"].transpose("run", "t").values, float)
            low, high = np.percentile(values, [10.0, 90.0], axis=0)
        return cls.from_summary(summary, low_A=low, high_A=high, band_k=band_k, v0=v0,
                                bias_voltage=bias, source=source,
                                band_label="10-90 % of runs",
                                rows=getattr(params, "rows", None),
                                cols=getattr(params, "cols", None),
                                etch_rate=getattr(params, "etch_rate", None))

    @classmethod
    def from_result(cls, result, *, band: str = "auto", band_k: float = 1.0) -> ModelCurve:
        """A model curve from an :class:`~condperc.experiment.ExperimentResult`.

        ``band="auto"`` uses the 10–90 % range of the runs' currents from
        ``result.dataset``, ``"std"`` mean ± ``band_k`` · std.
        """
        return cls._with_dataset(result.summary, getattr(result, "dataset", None),
                                 getattr(result, "params", None), band=band,
                                 band_k=band_k, source="experiment result")

    @classmethod
    def from_folder(cls, path: str | os.PathLike, *, band: str = "auto",
                    band_k: float = 1.0, times="snapshots") -> ModelCurve:
        """A model curve from an output folder of ``condperc run``.

        Reads ``summary.csv`` (required), ``runs.nc`` (for the 10–90 % band,
        if present) and ``params.toml`` (for ``v0``, if present).

        Parameters
        ----------
        path : path-like
        band, band_k
            As for :func:`as_model`.
        times : "snapshots", "steps" or array_like
            ``"snapshots"``: the etch times of ``summary.csv``.  ``"steps"``:
            every etch step ``dt`` of the run (and the snapshots), the
            finest times the run has: each run's contact history
            (``contacts/run-K.npz``) is re-solved there with the run's own
            contact resistances, so at the snapshots the values are those
            of ``summary.csv``.  An array: those etch times, re-solved alike.

        Raises
        ------
        InputFileError
            The folder or its ``summary.csv`` is missing or malformed; for
            re-solved times, the folder has no ``manifest.json`` or misses a
            run's contact history.
        """
        folder = Path(path)
        if not folder.is_dir():
            raise InputFileError(f"{folder}: no such result folder"
                                 if not folder.exists() else f"{folder}: not a folder")
        summary_path = folder / "summary.csv"
        if not summary_path.is_file():
            raise InputFileError(f"{summary_path}: no such file (is {folder} an output "
                                 "folder of condperc run?)")
        import pandas as pd  # lazy: keeps `import condperc` fast

        try:
            summary = pd.read_csv(summary_path)
        except (OSError, ValueError, pd.errors.ParserError) as exc:
            raise InputFileError(f"{summary_path}: cannot read ({exc})") from None
        dataset = None
        nc = folder / "runs.nc"
        if nc.is_file():
            import xarray as xr  # lazy: keeps `import condperc` fast

            try:
                with xr.open_dataset(nc) as ds:
                    dataset = ds.load()
            except (OSError, ValueError, RuntimeError) as exc:
                raise InputFileError(f"{nc}: cannot read ({exc})") from None
        params = None
        toml = folder / "params.toml"
        if toml.is_file():
            params = load_params(toml)
        if isinstance(times, str) and times == "snapshots":
            return cls._with_dataset(summary, dataset, params, band=band, band_k=band_k,
                                     source=str(summary_path))
        return _resolved(folder, summary, dataset, times, band=band, band_k=band_k)

    # ------------------------------------------------------------------ values
    @property
    def t_range(self) -> tuple[float, float]:
        """First and last snapshot etch time."""
        return float(self.t[0]), float(self.t[-1])

    def _eval(self, k: int, etch_time) -> np.ndarray:
        u = np.asarray(etch_time, dtype=float)
        uc = np.clip(u, self.t[0], self.t[-1])
        out = self._interp[k](uc)
        if k == 3:  # derivative: zero where the curve is held constant
            out = np.where((u < self.t[0]) | (u > self.t[-1]), 0.0, out)
        return out

    def mean(self, etch_time) -> np.ndarray:
        """Interpolated mean current Ī (A) at etch times."""
        return self._eval(0, etch_time)

    def mean_derivative(self, etch_time) -> np.ndarray:
        """dĪ/dt (A per etch-time unit) of the interpolant."""
        return self._eval(3, etch_time)

    def band_edges(self, etch_time) -> tuple[np.ndarray, np.ndarray]:
        """Interpolated low and high edge of the spread band (A)."""
        return self._eval(1, etch_time), self._eval(2, etch_time)

    @property
    def onset(self) -> float:
        """Etch time where the interpolated mean current leaves zero.

        The last snapshot with zero mean current before the first non-zero
        one (PCHIP is identically zero up to it), or ``t[0]`` if the mean
        is non-zero there.  NaN if the mean is zero everywhere.
        """
        nz = np.flatnonzero(self.mean_A != 0)
        if nz.size == 0:
            return float("nan")
        return float(self.t[max(nz[0] - 1, 0)])


def _resolved(folder: Path, summary, dataset, times, *, band: str, band_k: float):
    """The model curve of a result folder with every run re-solved at ``times``."""

    if band not in _BANDS:
        raise ParameterError(f"band: must be one of {', '.join(_BANDS)}, got {band!r}")
    snapshots = np.asarray(summary["t"], dtype=float)
    if dataset is not None and "run" in dataset.coords:
        ks = [int(k) for k in dataset["run"].values]
    else:
        ks = sorted(int(p.stem.split("-")[1]) for p in (folder / "contacts").glob("run-*.npz"))
    stored = (isinstance(times, str) and times == "steps" and dataset is not None
              and "conductance_steps_S" in dataset and (folder / "params.toml").is_file())
    if not ks and not stored:
        raise InputFileError(f"{folder}: no contact histories (contacts/run-K.npz) to "
                             "re-solve at finer times")
    grid = None
    curves = []
    params = None
    if stored:
        # the experiment sampled G at every etch step: its curves, without a re-solve
        params = load_params(folder / "params.toml")
        grid = np.asarray(dataset["t_step"].values, dtype=float)
        curves = list(params.bias_voltage * np.asarray(dataset["conductance_steps_S"].values,
                                                       dtype=float))
        ks = []
    for k in ks:
        try:
            run, params, rng = open_result_run(folder, k)
        except InputFileError:
            raise
        except CondpercError as exc:
            raise InputFileError(f"{folder}: run {k}: {exc}") from None
        if grid is None:
            grid = _grid(times, params, snapshots)
        curves.append(params.bias_voltage * np.asarray(
            conductance_history(run, times=grid, params=params, rng=rng).conductance, dtype=float))
    currents = np.stack(curves)
    n = currents.shape[0]
    mean = currents.mean(axis=0)
    std = currents.std(axis=0, ddof=1 if n > 1 else 0)
    low = high = None
    label = None
    if band != "std":
        low, high = np.percentile(currents, [10.0, 90.0], axis=0)
        label = "10-90 % of runs"
    what = "every etch step" if isinstance(times, str) else "the given times"
    how = "sampled" if stored else "re-solved"
    return ModelCurve.from_summary(
        {"t": grid, "current_mean_A": mean, "current_std_A": std}, low_A=low, high_A=high,
        band_k=band_k, runs=n, v0=params.v0, bias_voltage=params.bias_voltage,
        source=f"{folder} ({n} runs {how} at {what}, {grid.size} etch times)",
        band_label=label, rows=params.rows, cols=params.cols, etch_rate=params.etch_rate)


def _grid(times, params, snapshots: np.ndarray) -> np.ndarray:
    """The etch times to re-solve at: every step ``dt`` and the snapshots, or those given."""
    if isinstance(times, str):
        if times != "steps":
            raise ParameterError(f"times: must be 'snapshots', 'steps' or etch times, "
                                 f"got {times!r}")
        n = math.floor(params.t_max / params.dt + 1e-9)
        steps = np.round(params.dt * np.arange(1, n + 1), 12)
        return np.union1d(steps, snapshots)
    try:
        grid = np.asarray(times, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ParameterError(f"times: expected etch times, got {times!r}") from None
    if grid.size < 2 or not np.all(np.isfinite(grid)) or np.any(np.diff(grid) <= 0):
        raise ParameterError("times: at least 2 finite, strictly increasing etch times")
    return grid


def as_model(model, *, band: str = "auto", band_k: float = 1.0) -> ModelCurve:
    """Turn what a user passes as "the model" into a :class:`ModelCurve`.

    Accepts a ModelCurve (returned as it is: its band is already made), an
    ExperimentResult (anything with ``summary`` and ``params``), the path of
    an output folder, or a table with columns ``t``, ``current_mean_A`` and
    ``current_std_A`` (which has only the std band).

    Parameters
    ----------
    model : ModelCurve, ExperimentResult, path or pandas.DataFrame
        The model's ensemble curve in one of its forms.
    band : {"auto", "quantile", "std"}, optional
        Which spread band to use when there is a choice.
    band_k : float, optional
        Width of a ``"std"`` band in standard deviations.

    Returns
    -------
    ModelCurve
        The mean current and its band against etch time.

    Raises
    ------
    ParameterError
        For an unknown ``band`` or an object of none of these kinds.
    InputFileError
        For a folder that is not a finished experiment.

    See Also
    --------
    ModelCurve : What it returns.

    Examples
    --------
    >>> import condperc as cp
    >>> from condperc import labdata
    >>> res = cp.run_experiment(cp.preset("paper", rows=3, cols=3, t_max=2), runs=2, rng=1)
    >>> labdata.as_model(res).t.tolist()
    [1.0, 2.0]
    """
    if band not in _BANDS:
        raise ParameterError(f"band: must be one of {', '.join(_BANDS)}, got {band!r}")
    if isinstance(model, ModelCurve):
        return model
    if isinstance(model, (str, os.PathLike)):
        return ModelCurve.from_folder(model, band=band, band_k=band_k)
    if hasattr(model, "summary") and hasattr(model, "params"):
        return ModelCurve.from_result(model, band=band, band_k=band_k)
    if isinstance(model, Mapping) or hasattr(model, "current_mean_A") or _is_frame(model):
        if band == "percentile":
            raise ParameterError("band: 'percentile' needs the per-run currents; a summary "
                                 "table has only means and standard deviations")
        return ModelCurve.from_summary(model, band_k=band_k)
    raise ParameterError("model: expected a ModelCurve, an ExperimentResult, a result folder "
                         f"or a summary table, got {type(model).__name__}")


def _is_frame(obj: Any) -> bool:
    return hasattr(obj, "columns") and hasattr(obj, "__getitem__")


@dataclass(frozen=True)
class ScaledModel:
    """A model curve on the lab's axes: I(τ_lab) = a · Ī((τ_lab − t0) / τ).

    Attributes
    ----------
    model : ModelCurve
    time_scale_s : float
        τ, lab seconds per etch-time unit (> 0).
    time_offset_s : float
        t0, the lab time (s) that etch time 0 maps to.
    current_scale : float
        a, lab current per model current (dimensionless).

    See Also
    --------
    predict : Makes one from an etch rate.
    LabFit : Holds the fitted one.

    Examples
    --------
    >>> from condperc import labdata
    >>> scaled = labdata.predict(labdata.demo_model(), etch_rate="2 nm/s", v0="50 nm")
    >>> round(scaled.time_scale_s, 9)
    25.0
    """

    model: ModelCurve
    time_scale_s: float
    time_offset_s: float = 0.0
    current_scale: float = 1.0

    def __repr__(self) -> str:
        """One line: the three scales."""
        return (f"ScaledModel(tau = {self.time_scale_s:.4g} s, t0 = {self.time_offset_s:.4g} s, "
                f"a = {self.current_scale:.4g})")

    def __post_init__(self):
        for name in ("time_scale_s", "time_offset_s", "current_scale"):
            v = getattr(self, name)
            if isinstance(v, bool) or not np.isfinite(v):
                raise ParameterError(f"{name}: must be a finite number, got {v!r}")
            object.__setattr__(self, name, float(v))
        if self.time_scale_s <= 0:
            raise ParameterError(f"time_scale_s: must be positive, got {self.time_scale_s!r}")

    def etch_time(self, time_s) -> np.ndarray:
        """The etch time that lab time ``time_s`` (s) corresponds to."""
        return (np.asarray(time_s, dtype=float) - self.time_offset_s) / self.time_scale_s

    def current(self, time_s) -> np.ndarray:
        """Predicted mean current (A) at lab times (s)."""
        return self.current_scale * self.model.mean(self.etch_time(time_s))

    def band(self, time_s) -> tuple[np.ndarray, np.ndarray]:
        """Low and high edge (A) of the scaled spread band at lab times (s)."""
        lo, hi = self.model.band_edges(self.etch_time(time_s))
        lo, hi = self.current_scale * lo, self.current_scale * hi
        return np.minimum(lo, hi), np.maximum(lo, hi)

    @property
    def time_range_s(self) -> tuple[float, float]:
        """The lab times (s) of the model's first and last snapshot."""
        a, b = self.model.t_range
        return (self.time_offset_s + self.time_scale_s * a,
                self.time_offset_s + self.time_scale_s * b)
