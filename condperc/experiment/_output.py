"""The output folder of an experiment: checkpoints, data files, figures.

Layout of ``DIR``::

    manifest.json     what the folder holds: parameters, seed, times, backend
    params.toml       the complete parameter set (re-run with --config)
    summary.csv       one row per etch time
    runs.nc           NetCDF, every variable over (run, t); attributes: parameters, seed
    contacts/run-K.npz  run K's EtchRun (condperc.load_run)
    runs/run-K.npz      run K's per-time statistics (the checkpoint)
    runs/run-K.etch.npz the state of run K's etch while it runs (long etches; removed
                        when it completes)
    figures/          PNG figures and a GIF of one run's etch

Every file is written to a temporary name in the same folder and renamed
into place, so an interrupted experiment never leaves a partial file that a
later run would take as complete.  Run K counts as finished when
``runs/run-K.npz`` exists and verifies (checksum, run index, seed, and the
hash of ``contacts/run-K.npz``; see :mod:`._checkpoints`); running the same
experiment again resumes, and computes again any run whose files fail.
"""

from __future__ import annotations

import contextlib
import fnmatch
import json
import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._checkpoints import (
    checkpoint_arrays,
    etch_checkpoint_problem,
    file_sha256,
    read_checkpoint,
    run_seed_text,
)
from .._deprecation import TupleCompat, keyword_only
from .._errors import CondpercError, InputFileError
from .._io import (
    LOCK_NAME,
    TEMPORARY_GLOB,
    FolderLock,
    atomic_path,
    atomic_write_npz,
    atomic_write_text,
    make_folder,
    refuse_links,
)
from .._params import Params, save_params
from .._record import (
    MANIFEST,
    SIZE_VARIABLES,
    STEP_VARIABLES,
    VARIABLES,
    RunRecord,
    size_bins,
    step_grid,
)
from .._version import __version__
from ..circuit import contact_resistance_quantiles, sheet_factor, wire_resistivity
from ..mechanics import MechanicsOptions, load_run
from ..plotting._figures import draw_all

_LOG = logging.getLogger("condperc")

__all__ = ["RunStore", "atomic_path", "make_dataset", "make_summary", "wilson_interval"]

#: What condperc writes in an output folder (none of them may be a symbolic link).
OWN_NAMES = (MANIFEST, "params.toml", "summary.csv", "runs.nc", "contacts", "runs", "figures")


def options_identity(mechanics_options) -> dict:
    """The identity entry of a folder's mechanics options: ``{}`` for the defaults.

    Only options other than the defaults are recorded, so that a folder
    written without them (or before there were options) is still the same
    experiment.
    """
    if mechanics_options is None or mechanics_options == MechanicsOptions():
        return {}
    return {"mechanics_options": json.loads(mechanics_options.to_json())}


def _identity(params: Params, root: np.random.SeedSequence, times, backend,
              mechanics_options=None) -> dict:
    return dict(condperc=__version__, params=params.to_dict(), seed=str(root.entropy),
                spawn_key=list(root.spawn_key), times=[float(t) for t in times],
                backend=backend, **options_identity(mechanics_options))


class RunStore:
    """Checkpoints of one experiment in its output folder."""

    def __init__(self, path: Path, identity: dict, runs: int, root=None,
                 shapes: dict | None = None):
        self.path = path
        self.identity = identity
        self.runs = runs
        self.root = root
        self.shapes = shapes or {}

    @classmethod
    def open(cls, out, params, root, times, runs, backend, *, force: bool = False,
             mechanics_options=None) -> RunStore:
        """Create ``out`` or reopen it to resume; refuse a folder of another experiment.

        Also refused: a folder another condperc process is writing (see
        :class:`condperc._io.FolderLock`; the lock is held until
        :meth:`close`), symbolic links among condperc's files and
        subfolders, and (unless ``force``) fewer runs than the folder's
        experiment has, which would replace its summary, runs.nc and
        figures by those of fewer runs.
        """
        path = Path(out)
        identity = _identity(params, root, times, backend, mechanics_options)
        cls._check(path, identity, runs, force)  # refuse before creating anything
        for sub in ("", "contacts", "runs", "figures"):
            make_folder(path / sub)
        if not os.access(path, os.W_OK):
            raise InputFileError(f"{path}: cannot write the output folder (not writable)")
        lock = FolderLock(path).acquire()
        try:
            # again: another process may have written before the lock was ours
            cls._check(path, identity, runs, force, locked=True)
            bins = size_bins(params.n_wires)
            n_steps = step_grid(params, np.asarray(times, dtype=float)).size
            shapes = {**{name: (len(times),) for name in VARIABLES},
                      **{name: (len(times), bins) for name in SIZE_VARIABLES},
                      **{name: (n_steps,) for name in STEP_VARIABLES}}
            store = cls(path, identity, runs, root, shapes)
            store._lock = lock
            # under the lock, every temporary file is one of a process that has ended
            store._clean_temporaries()
            atomic_write_text(path / MANIFEST, json.dumps(
                dict(condperc=__version__, identity=identity, runs=runs), indent=1))
        except BaseException:
            lock.release()
            raise
        return store

    def close(self) -> None:
        """Release the folder's lock (the experiment is written)."""
        lock = getattr(self, "_lock", None)
        if lock is not None:
            lock.release()

    @classmethod
    def _check(cls, path: Path, identity: dict, runs: int, force: bool, *,
               locked: bool = False) -> None:
        try:
            if path.is_dir() and not locked:
                FolderLock(path).probe()  # a folder in use: say so, whatever it holds
                refuse_links(path, OWN_NAMES)
            old = cls._inspect(path)
        except OSError as exc:  # e.g. a folder that may not be listed
            raise InputFileError(f"{path}: cannot read the output folder "
                                 f"({exc.strerror or exc})") from None
        if old is not None and old.get("identity") != identity:
            diff = _first_difference(old.get("identity", {}), identity)
            raise CondpercError(
                f"{path}: holds an experiment with other settings ({diff}); "
                "choose another output folder"
            )
        stored = old.get("runs") if old is not None else None
        if (not force and isinstance(stored, int) and not isinstance(stored, bool)
                and runs < stored):
            finished = sum(1 for _ in path.glob("runs/run-[0-9][0-9][0-9][0-9][0-9].npz"))
            raise CondpercError(
                f"{path}: holds an experiment of {stored} runs ({finished} finished); "
                f"runs={runs} would replace its summary, runs.nc and figures by those of "
                f"{runs} (pass force=True to do that, or choose another output folder)")

    @staticmethod
    def _inspect(path: Path) -> dict | None:
        """The manifest of an existing output folder; None for a new or empty one."""
        if path.exists() and not path.is_dir():
            raise InputFileError(f"{path}: exists and is not a folder")
        if not path.is_dir():
            return None
        manifest = path / MANIFEST
        if manifest.exists():
            try:
                old = json.loads(manifest.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise InputFileError(f"{manifest}: unreadable manifest ({exc})") from None
            if not isinstance(old, dict):
                raise InputFileError(f"{manifest}: unreadable manifest (not a JSON object)")
            return old
        # a folder condperc created and was stopped in before its manifest: the lock,
        # temporary files and empty subfolders
        leftover = {LOCK_NAME, "contacts", "runs", "figures"}
        for entry in path.iterdir():
            if fnmatch.fnmatch(entry.name, TEMPORARY_GLOB) and entry.is_file():
                continue
            if entry.name not in leftover or (entry.is_dir() and not entry.is_symlink()
                                              and any(entry.iterdir())):
                raise CondpercError(f"{path}: is not empty and is not a condperc output folder")
        return None

    def _clean_temporaries(self):
        for tmp in self.path.rglob(TEMPORARY_GLOB):
            with contextlib.suppress(OSError):
                tmp.unlink()

    def _stats_path(self, k: int) -> Path:
        return self.path / "runs" / f"run-{k:05d}.npz"

    def etch_checkpoint_path(self, k: int) -> Path:
        """Where run k's unfinished etch keeps its state (deleted when it completes)."""
        return self.path / "runs" / f"run-{k:05d}.etch.npz"

    def contacts_path(self, k: int) -> Path:
        return self.path / "contacts" / f"run-{k:05d}.npz"

    def _seed_text(self, k: int) -> str:
        root = self.root
        return run_seed_text(np.random.SeedSequence(root.entropy,
                                                    spawn_key=(*root.spawn_key, k)))

    def finished(self) -> dict[int, dict[str, np.ndarray]]:
        """Per-time values of every finished run (index < runs) whose checkpoint verifies.

        A checkpoint that fails (see :mod:`._checkpoints`) is reported in one
        line on the ``condperc`` logger and its run is left to be computed
        again; it is never used.
        """
        done = {}
        for k in range(self.runs):
            p = self._stats_path(k)
            if not (p.exists() or p.is_symlink()):
                continue
            values, reason = read_checkpoint(p, self.contacts_path(k), k, self._seed_text(k),
                                             self.shapes)
            if values is None:
                _LOG.warning("%s: damaged checkpoint (%s); run %d is computed again",
                             p, reason, k)
                continue
            done[k] = values
        return done

    def discard_bad_etch_checkpoints(self, ks, params: Params) -> None:
        """Remove, with a one-line report, unfinished-etch states that cannot be resumed from."""
        for k in ks:
            p = self.etch_checkpoint_path(k)
            if not (p.exists() or p.is_symlink()):
                continue
            reason = etch_checkpoint_problem(p, params.to_dict())
            if reason is not None:
                _LOG.warning("%s: damaged etch checkpoint (%s); run %d starts its etch again",
                             p, reason, k)
                with contextlib.suppress(FileNotFoundError):
                    p.unlink()

    def save_run(self, rec: RunRecord) -> None:
        # contacts first: a stats file is the mark of a finished run, and holds their hash
        contacts = self.contacts_path(rec.k)
        rec.run.save(contacts)
        atomic_write_npz(self._stats_path(rec.k), checkpoint_arrays(
            rec.values, rec.k, self._seed_text(rec.k), file_sha256(contacts)))

    def load_run(self, k: int):
        p = self.contacts_path(k)
        return load_run(p) if p.exists() else None

    def finalize(self, result, *, figures: bool = True) -> None:
        """Write params.toml, summary.csv, runs.nc and the figures."""
        save_params(result.params, self.path / "params.toml")
        with atomic_path(self.path / "summary.csv") as tmp:
            result.summary.to_csv(tmp, index=False, float_format="%.10g")
        with atomic_path(self.path / "runs.nc") as tmp:
            result.dataset.to_netcdf(tmp)
        if figures:
            draw_all(result, self.path / "figures")


def _first_difference(old: dict, new: dict) -> str:
    for key in ("condperc", "params", "seed", "spawn_key", "times", "backend",
                "mechanics_options"):
        a, b = old.get(key), new.get(key)
        if key == "mechanics_options" and (a is None or b is None) and a != b:
            return (f"mechanics options {'other than the defaults' if a else 'the defaults'} "
                    f"there, {'other options' if b else 'the defaults'} now")
        if key in ("params", "mechanics_options") and isinstance(a, dict) and isinstance(b, dict):
            for name in sorted(set(a) | set(b)):
                if a.get(name) != b.get(name):
                    return f"{name} = {a.get(name)!r} there, {b.get(name)!r} now"
        elif a != b:
            return f"{key} differs"
    return "unknown difference"


def make_dataset(records: dict[int, dict[str, np.ndarray]], params: Params, root, times,
                 backend: str, mechanics_options=None):
    """An xarray Dataset over (run, t) from per-run values."""
    import xarray as xr  # lazy: keeps `import condperc` fast

    ks = sorted(records)
    data_vars = {}
    for name, (unit, doc) in VARIABLES.items():
        arr = np.stack([records[k][name] for k in ks])
        data_vars[name] = (("run", "t"), arr, {"units": unit or "1", "long_name": doc})
    for name, (unit, doc) in SIZE_VARIABLES.items():
        arr = np.stack([records[k][name] for k in ks])
        data_vars[name] = (("run", "t", "size_bin"), arr, {"units": unit, "long_name": doc})
    for name, (unit, doc) in STEP_VARIABLES.items():
        arr = np.stack([records[k][name] for k in ks])
        data_vars[name] = (("run", "t_step"), arr, {"units": unit, "long_name": doc})
    # G per square: G (cols - 1) / rows for the bus bars (circuit.sheet_factor)
    data_vars["sheet_conductance_S_sq"] = (
        ("run", "t"), data_vars["conductance_S"][1] * sheet_factor(params),
        {"units": "S/sq", "long_name": "sheet conductance: conductance_S x the number of "
                                        "squares between the electrodes"})
    attrs = {f"param_{k}": (int(v) if isinstance(v, bool) else v)
             for k, v in params.to_dict().items()}
    # the per-contact resistance distribution the runs drew from, and the wires' resistivity
    q05, q50, q95 = (float(x) for x in contact_resistance_quantiles(params))
    attrs.update(contact_resistance_q05_ohm=q05, contact_resistance_median_ohm=q50,
                 contact_resistance_q95_ohm=q95, wire_resistivity_ohm_m=wire_resistivity(params))
    attrs.update(mechanics_options=(mechanics_options or MechanicsOptions()).to_json())
    attrs.update(seed=str(root.entropy), condperc_version=__version__, backend=backend,
                 title="condperc virtual etch-conductance experiment",
                 source="condperc (model of Silverberg 2008, arXiv:0810.3048)")
    t = np.asarray(times, dtype=float)
    coords = {"run": np.array(ks, dtype=np.int64),
              "t": ("t", t, {"long_name": "etch time", "units": "1",
                             "comment": f"1 t exposes v0 = {params.v0:g} m of the longest wire"}),
              "exposed_length": ("t", params.v0 * t,
                                 {"long_name": "exposed length of the longest wire, v0 t",
                                  "units": "m"}),
              "size_bin": np.arange(size_bins(params.n_wires)),
              "t_step": ("t_step", step_grid(params, t),
                         {"long_name": "etch time of every etch step dt and snapshot",
                          "units": "1"})}
    if params.etch_rate > 0:
        coords["time"] = ("t", t * (params.v0 / params.etch_rate),
                          {"long_name": "time since the etch began, t v0 / etch_rate",
                           "units": "s"})
    return xr.Dataset(data_vars, coords=coords, attrs=attrs)


@dataclass(frozen=True, repr=False)
class ProportionInterval(TupleCompat):
    """A confidence interval of a binomial proportion, as :func:`wilson_interval` gives it.

    Attributes
    ----------
    low, high : ndarray
        The interval's bounds, within [0, 1], one per point.
    level : float
        Its confidence level (0.95 for z = 1.96).

    See Also
    --------
    wilson_interval : Computes it.

    Examples
    --------
    >>> from condperc.experiment import wilson_interval
    >>> wilson_interval([0, 5, 10], 10)
    ProportionInterval(3 points, 95%, low 0..0.722, high 0.278..1)
    """

    low: np.ndarray
    high: np.ndarray
    level: float

    _tuple_fields = ("low", "high")
    _tuple_origin = "wilson_interval()"

    def __repr__(self) -> str:
        lo, hi = np.atleast_1d(self.low), np.atleast_1d(self.high)
        return (f"ProportionInterval({lo.size} point{'s' if lo.size != 1 else ''}, "
                f"{self.level:.0%}, low {lo.min():.3g}..{lo.max():.3g}, "
                f"high {hi.min():.3g}..{hi.max():.3g})")



@keyword_only("z")
def wilson_interval(successes, n, *, z: float = 1.959963984540054):
    """Wilson score interval of a binomial proportion (default 95 %).

    Parameters
    ----------
    successes : array_like
        Number of successes (e.g. runs that span) at each point.
    n : int
        Number of trials (runs).
    z : float, optional
        Normal quantile of the interval (1.96 for 95 %).

    Returns
    -------
    ProportionInterval
        ``.low`` and ``.high``: the interval's bounds, within [0, 1]
        (unpacking it as ``low, high`` still works for one release, with a
        warning).

    Raises
    ------
    ZeroDivisionError
        If ``n`` is 0.

    See Also
    --------
    run_experiment : Reports P_span with this interval.

    Examples
    --------
    >>> from condperc.experiment import wilson_interval
    >>> ci = wilson_interval(0, 20)
    >>> round(float(ci.low), 3), round(float(ci.high), 3)
    (0.0, 0.161)
    """
    successes = np.asarray(successes, dtype=float)
    p = successes / n
    denom = 1.0 + z**2 / n
    centre = (p + z**2 / (2 * n)) / denom
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / denom
    level = float(math.erf(z / math.sqrt(2.0)))
    return ProportionInterval(centre - half, centre + half, level)


def make_summary(ds, params: Params):
    """One row per etch time: the columns of ``summary.csv``.

    Beside the etch time ``t``: ``exposed_length_nm`` (v0 t, the longest
    wire's) and, when ``params.etch_rate`` is set, ``time_s`` (t v0 /
    etch_rate, seconds since the etch began).
    """
    import pandas as pd  # lazy: keeps `import condperc` fast

    n = ds.sizes["run"]
    spans = ds["spans"].values.astype(float)
    ci = wilson_interval(spans.sum(axis=0), n)
    lo, hi = ci.low, ci.high
    g = ds["conductance_S"].values
    sheet = sheet_factor(params)
    cur = ds["current_A"].values
    ddof = 1 if n > 1 else 0
    out = pd.DataFrame({
        "t": ds["t"].values,
        "p_span": spans.mean(axis=0),
        "p_span_low": lo,
        "p_span_high": hi,
        "p_contact": ds["p_contact"].values.mean(axis=0),
        "mean_size": ds["mean_size"].values.mean(axis=0),
        "largest_fraction": ds["largest"].values.mean(axis=0) / params.n_wires,
        "strength": ds["strength"].values.mean(axis=0),
        "conductance_mean_S": g.mean(axis=0),
        "conductance_std_S": g.std(axis=0, ddof=ddof),
        "current_mean_A": cur.mean(axis=0),
        "current_std_A": cur.std(axis=0, ddof=ddof),
        "runs": np.full(ds.sizes["t"], n),
        # after the original columns: S per square (circuit.sheet_factor)
        "sheet_conductance_mean_S_sq": g.mean(axis=0) * sheet,
        "sheet_conductance_std_S_sq": g.std(axis=0, ddof=ddof) * sheet,
    })
    t = out["t"].to_numpy()
    out["exposed_length_nm"] = t * params.v0 * 1e9
    if params.etch_rate > 0:
        out["time_s"] = t * (params.v0 / params.etch_rate)
    return out

