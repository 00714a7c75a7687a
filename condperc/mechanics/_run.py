"""The etch: :func:`simulate_etch`, its result :class:`EtchRun`, and its file format."""

from __future__ import annotations

import json
import os
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import networkx as nx
import numpy as np
from tqdm.auto import tqdm

from .._errors import CondpercError, ConvergenceError, InputFileError, ParameterError
from .._history import ContactHistory, Contacts, _readonly
from .._io import atomic_write_npz, npz_headers
from .._params import Params, params_from_dict
from ._model import ArrayModel
from ._options import DEFAULT_OPTIONS, MechanicsOptions, resolve_options
from ._relax import Bundles, ContactLog, RelaxInfo, relax
from ._sliding import is_member, relax_sliding

#: The relaxation of each contact model (``Params.contact_model``).
_RELAX = {"welded": relax, "sliding": relax_sliding}

__all__ = ["EtchRun", "load_run", "simulate_etch"]

_FORMAT = "condperc.EtchRun"
_FORMAT_VERSION = 1
_TIME_MATCH = 1e-9  # snapshot times are matched to this absolute tolerance


@dataclass(frozen=True, repr=False)
class EtchRun(ContactHistory):
    """One simulated etch: the contact history plus the mechanics behind it.

    Attributes
    ----------
    rows, cols, contacts, times, boundary
        As in :class:`condperc.ContactHistory`; ``contacts.t_on`` is the
        etch step at which each contact formed, or with
        ``params.contact_time_resolution`` the time within the step at which
        its snap happened (to that resolution).
    params : Params
        The parameters of the run.
    length_factors : ndarray (N,)
        ``s_k``: wire k is exposed by ``v0 * t * s_k``.
    displacements : ndarray (T, N, 2)
        In-plane tip displacement of every wire at every snapshot time (m).
    residual : ndarray (T,)
        Largest net force on a free bundle at each snapshot (N).
    min_gap : ndarray (T,)
        Smallest tip-tip gap in the array at each snapshot (m), contacts
        included (so it is the contact distance once a contact exists).
    iterations : ndarray of int (T,)
        Relaxation iterations spent since the previous snapshot.
    converged : ndarray of bool (T,)
        Whether every relaxation up to that snapshot reached its tolerance
        (a run that fails raises :class:`ConvergenceError` instead, so this
        is all True for a run that exists).
    options : MechanicsOptions
        The solver options the run was relaxed with (saved with it).

    See Also
    --------
    simulate_etch : Makes one.
    load_run : Reads one written by :meth:`save`.
    condperc.ContactHistory : The contacts alone, which the circuit and the
        percolation analysis take.

    Examples
    --------
    >>> import condperc as cp
    >>> run = cp.simulate_etch(cp.preset("paper", rows=6, cols=6, t_max=6), rng=1)
    >>> run
    EtchRun(6x6, 16 contacts, t = 1..6, rigid, converged)
    >>> run.displacements.shape  # (snapshot, wire, x/y), metres
    (6, 36, 2)
    >>> run.contacts.count_at(5), run.contacts.count_at(6)
    (0, 16)
    >>> print(f"{run.min_gap[-1]:.3e}")  # the contact distance, 0.165 nm
    1.650e-10
    """

    params: Params | None = None
    length_factors: np.ndarray = field(default_factory=lambda: np.empty(0))
    displacements: np.ndarray = field(default_factory=lambda: np.empty((0, 0, 2)))
    residual: np.ndarray = field(default_factory=lambda: np.empty(0))
    min_gap: np.ndarray = field(default_factory=lambda: np.empty(0))
    iterations: np.ndarray = field(default_factory=lambda: np.empty(0, np.int64))
    converged: np.ndarray = field(default_factory=lambda: np.empty(0, bool))
    options: MechanicsOptions = DEFAULT_OPTIONS

    def __post_init__(self):
        super().__post_init__()
        if not isinstance(self.params, Params):
            raise CondpercError("params: an EtchRun needs its Params")
        if not isinstance(self.options, MechanicsOptions):
            raise CondpercError("options: an EtchRun's options must be a MechanicsOptions")
        n, nt = self.rows * self.cols, self.times.size
        arrays = dict(
            length_factors=(np.float64, (n,)),
            displacements=(np.float64, (nt, n, 2)),
            residual=(np.float64, (nt,)),
            min_gap=(np.float64, (nt,)),
            iterations=(np.int64, (nt,)),
            converged=(np.bool_, (nt,)),
        )
        for name, (dtype, shape) in arrays.items():
            a = np.asarray(getattr(self, name), dtype=dtype)
            if a.shape != shape:
                raise CondpercError(f"{name}: expected shape {shape}, got {a.shape}")
            object.__setattr__(self, name, _readonly(a))

    # -- queries ------------------------------------------------------------
    def _index(self, t: float) -> int:
        hit = np.flatnonzero(np.abs(self.times - float(t)) <= _TIME_MATCH)
        if hit.size == 0:
            raise CondpercError(
                f"t: {t!r} is not a snapshot time of this run; snapshots are at "
                f"{', '.join(f'{x:g}' for x in self.times)}"
            )
        return int(hit[0])

    @property
    def sites(self) -> np.ndarray:
        """(N, 2) rest positions (m): wire (r, c) at (c * pitch, r * pitch)."""
        r, c = np.divmod(np.arange(self.n_wires), self.cols)
        return np.column_stack((c, r)) * self.params.pitch

    def tip_positions(self, t: float) -> np.ndarray:
        """(N, 2) tip positions (m) at snapshot time ``t``, rest site plus displacement.

        Raises
        ------
        CondpercError
            If ``t`` is not one of :attr:`times`.
        """
        return self.sites + self.displacements[self._index(t)]

    def exposed_lengths(self, t: float) -> np.ndarray:
        """(N,) exposed length of every wire at etch time ``t`` (m): ``v0 t s_k``."""
        return self.params.v0 * float(t) * self.length_factors

    def diagnostics(self, t: float) -> dict:
        """Force residual (N), smallest gap (m), iterations and convergence at ``t``."""
        k = self._index(t)
        return dict(residual=float(self.residual[k]), min_gap=float(self.min_gap[k]),
                    iterations=int(self.iterations[k]), converged=bool(self.converged[k]))

    def graph(self, t: float | None = None) -> nx.Graph:
        """The contacts present at ``t`` as a :class:`networkx.Graph`.

        Nodes carry ``row``, ``col``, ``site`` (rest position, m) and ``pos``:
        the tip position (m) when ``t`` is a snapshot time, else the site.
        Edges carry ``t_on``.
        """
        g = super().graph(t)
        sites = self.sites
        tips = sites
        if t is not None and np.any(np.abs(self.times - float(t)) <= _TIME_MATCH):
            tips = self.tip_positions(t)
        for k in range(self.n_wires):
            g.nodes[k]["site"] = (float(sites[k, 0]), float(sites[k, 1]))
            g.nodes[k]["pos"] = (float(tips[k, 0]), float(tips[k, 1]))
        return g

    # -- files --------------------------------------------------------------
    def save(self, path: str | os.PathLike) -> None:
        """Write the run to ``path`` (npz, no pickle), atomically; exact round trip.

        Read it back with :func:`condperc.load_run`; the file is a plain zip
        of ``.npy`` arrays plus the parameters as JSON, readable with
        ``numpy.load(path, allow_pickle=False)``; the solver options are
        stored as JSON too.
        """
        path = Path(path)
        arrays = dict(
            format=np.array(_FORMAT), format_version=np.array(_FORMAT_VERSION),
            params_json=np.array(json.dumps(self.params.to_dict(), sort_keys=True)),
            options_json=np.array(self.options.to_json()),
            rows=np.array(self.rows), cols=np.array(self.cols),
            boundary=np.array(self.boundary),
            contact_i=self.contacts.i, contact_j=self.contacts.j,
            contact_t_on=self.contacts.t_on, times=self.times,
            length_factors=self.length_factors, displacements=self.displacements,
            residual=self.residual, min_gap=self.min_gap, iterations=self.iterations,
            converged=self.converged,
        )
        atomic_write_npz(path, arrays, compressed=True)


def _log_arrays(contacts: ContactLog) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The contact log as arrays i, j (int) and t_on, in the order the contacts formed."""
    log = np.array(contacts.items, dtype=float).reshape(-1, 3)
    return log[:, 0].astype(np.int64), log[:, 1].astype(np.int64), log[:, 2]


def load_run(path: str | os.PathLike) -> EtchRun:
    """Read an :class:`EtchRun` written by :meth:`EtchRun.save`.

    Parameters
    ----------
    path : str or path-like
        The ``.npz`` file.  It is read without pickle, and only after its
        arrays' headers have been checked against the run's size, so a
        damaged or foreign file cannot make it allocate more than a run of
        that size holds.

    Returns
    -------
    EtchRun
        Equal, array for array and bit for bit, to the run that was saved.

    Raises
    ------
    InputFileError
        If the file is missing, not an npz written by condperc, or malformed.

    See Also
    --------
    EtchRun.save : Writes the file.
    simulate_etch : Makes a run.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> import condperc as cp
    >>> run = cp.simulate_etch(cp.preset("paper", rows=4, cols=4, t_max=3), rng=0)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "run.npz"
    >>> run.save(path)
    >>> back = cp.load_run(path)
    >>> np.array_equal(back.displacements, run.displacements), back.params == run.params
    (True, True)
    """
    path = Path(path)
    try:
        _check_run_shapes(path)
        with np.load(path, allow_pickle=False) as z:
            if str(z["format"]) != _FORMAT:
                raise InputFileError(f"{path}: not a condperc etch run")
            if int(z["format_version"]) != _FORMAT_VERSION:
                raise InputFileError(f"{path}: unsupported etch-run format version "
                                     f"{int(z['format_version'])}")
            params = params_from_dict(json.loads(str(z["params_json"])))
            # a file without options was written by a version that had only the defaults
            options = (MechanicsOptions.from_json(str(z["options_json"]))
                       if "options_json" in z.files else DEFAULT_OPTIONS)
            return EtchRun(
                rows=int(z["rows"]), cols=int(z["cols"]), boundary=str(z["boundary"]),
                contacts=Contacts(z["contact_i"], z["contact_j"], z["contact_t_on"]),
                times=z["times"], params=params, length_factors=z["length_factors"],
                displacements=z["displacements"], residual=z["residual"],
                min_gap=z["min_gap"], iterations=z["iterations"], converged=z["converged"],
                options=options,
            )
    except InputFileError:
        raise
    except FileNotFoundError:
        raise InputFileError(f"{path}: no such etch-run file") from None
    except (OSError, zipfile.BadZipFile, KeyError, ValueError, TypeError,
            json.JSONDecodeError, EOFError, MemoryError) as exc:
        raise InputFileError(f"{path}: malformed etch-run file ({exc})") from None


def _check_run_shapes(path: Path) -> None:
    """Refuse an etch-run file whose arrays' headers do not fit its rows, cols and times.

    Only the headers and the two size scalars are read, so a damaged file
    cannot make :func:`load_run` allocate more than a run of its size holds.
    """
    headers = npz_headers(path)  # every array holds what its header declares
    shape = {name: header[0] for name, header in headers.items()}
    for name, ndim in (("rows", 0), ("cols", 0), ("times", 1), ("contact_i", 1)):
        if len(shape.get(name, (0, 0, 0, 0))) != ndim:
            raise InputFileError(f"{path}: not a condperc etch run ({name} missing or "
                                 "malformed)")
    with np.load(path, allow_pickle=False) as z:
        n = int(z["rows"]) * int(z["cols"])
    (nt,), nc = shape["times"], shape["contact_i"]
    expected = dict(contact_j=nc, contact_t_on=nc, length_factors=(n,),
                    displacements=(nt, n, 2), residual=(nt,), min_gap=(nt,),
                    iterations=(nt,), converged=(nt,))
    for name, want in expected.items():
        if shape.get(name) != want:
            raise InputFileError(f"{path}: malformed etch-run file ({name}: expected shape "
                                 f"{want}, got {shape.get(name)})")


def _snapshot_times(params: Params, times) -> np.ndarray:
    if times is None:
        out = np.arange(1.0, np.floor(params.t_max) + 1.0)
        return out if out.size else np.array([params.t_max])
    out = np.asarray(times, dtype=float).ravel()
    if out.size == 0 or not np.all(np.isfinite(out)):
        raise ParameterError("times: must be a non-empty list of finite etch times")
    if np.any(out <= 0) or np.any(out > params.t_max * (1 + 1e-12)):
        raise ParameterError(f"times: every snapshot time must lie in (0, t_max = "
                             f"{params.t_max:g}], got {out.min():g}..{out.max():g}")
    if np.any(np.diff(out) <= 0):
        raise ParameterError("times: must be strictly increasing")
    return out


def _step_times(params: Params, snapshots: np.ndarray) -> np.ndarray:
    grid = np.arange(1, int(np.floor(params.t_max / params.dt + 1e-9)) + 1) * params.dt
    grid = np.concatenate((grid, snapshots))
    grid = np.unique(np.round(grid, 12))
    return grid[grid <= snapshots[-1] + 1e-12]


def simulate_etch(params: Params, *, rng=None, times=None,
                  options: MechanicsOptions | None = None, progress: bool = False,
                  checkpoint: str | os.PathLike | None = None,
                  checkpoint_interval: float = 600.0) -> EtchRun:
    """Simulate the etch of one array and return its contact history.

    The exposed length of wire k grows as ``v0 * t * s_k`` with
    ``s_k ~ U[1 - length_spread, 1]``; at each etch step ``dt`` (and at each
    snapshot time) the tips are relaxed to mechanical equilibrium under
    their cantilever restoring forces and the tip van der Waals attraction
    of every pair within ``interaction_cutoff``.  A gap that closes to
    ``contact_distance`` becomes a permanent contact; touching tips slide
    around each other at the contact distance (``contact_model="sliding"``)
    or move together as one rigid bundle (``"welded"``).  See :mod:`condperc.mechanics` for the
    model and the method.

    Parameters
    ----------
    params : Params
        The model (array size, material, etch rate, boundary, ``dt``,
        ``t_max``, ``relax_tolerance``...).
    rng : int, Generator or None, keyword-only
        Seed of the length factors (and of the tiny kicks that break exact
        symmetry); the same seed gives the identical history.
    times : array_like, optional
        Snapshot times in ``(0, t_max]``, increasing; default every integer
        ``1..floor(t_max)``.  The etch stops at the last one.
    options : MechanicsOptions, optional
        The solver's knobs (trust radii, tolerances, iteration budgets,
        size thresholds); default ``MechanicsOptions()``.  They change how
        the equilibria are found, not the model.
    progress : bool
        Show a tqdm progress bar over the etch steps.
    checkpoint : path-like, optional
        A file (npz) to which the state of the etch is written, atomically,
        every ``checkpoint_interval`` seconds of wall time.  If it exists
        when the etch starts, the etch resumes from it (it must come from
        the same parameters, length factors and snapshot times) and gives
        the history an uninterrupted etch gives, bit for bit.  Deleted
        once the etch is complete.  For etches of hours (10^6 wires).  It is
        also written when a relaxation fails (:class:`ConvergenceError`):
        the state before the failing step, so the same call repeats it.
    checkpoint_interval : float
        Seconds between checkpoints.

    Returns
    -------
    EtchRun

    Raises
    ------
    ParameterError
        For bad ``times`` or ``options``, or a periodic array smaller than
        the interaction range.
    ConvergenceError
        If a relaxation does not reach equilibrium.
    InputFileError
        If ``checkpoint`` exists but is not a checkpoint of this etch (other
        parameters, seed, snapshot times or options) or is unreadable.

    See Also
    --------
    EtchRun : The result.
    MechanicsOptions : The solver's knobs.
    condperc.circuit.conductance_history : The conductance of the contacts.
    condperc.cluster_stats : Their clusters and spanning.

    Notes
    -----
    Contacts are detected at the etch steps: ``t_on`` is the first step
    (multiple of ``dt``, or snapshot time) at which the contact exists, so
    an onset is resolved to ``dt``.  With ``contact_time_resolution`` > 0 a
    step in which contacts form is bisected instead, and each snap (with
    the cascade it sets off) happens at its own time, known to that
    resolution: two free wires then touch at the analytic L* within 1e-6
    with dt = 0.05 (``condperc validate mechanics``).  Each snap then costs
    a relaxation per halving of the step (stopped at the first contact),
    about five times the etch at 1e-3 on a 20 x 20 array (BENCHMARKS.md),
    and histories change, not statistics (tests/test_mechanics_invariance.py).
    Cost: about one Newton iteration per quiet etch step and five per
    contact (snap, event, re-equilibration); see BENCHMARKS.md.

    Examples
    --------
    >>> import condperc as cp
    >>> run = cp.simulate_etch(cp.preset("paper", rows=6, cols=6, t_max=6), rng=1)
    >>> run.times
    array([1., 2., 3., 4., 5., 6.])
    >>> run.tip_positions(6).shape
    (36, 2)
    >>> len(run.contacts), bool(run.converged.all())
    (16, True)

    The solver's knobs change the path of the relaxation, not the model:

    >>> from condperc.mechanics import MechanicsOptions
    >>> params = cp.preset("paper", rows=6, cols=6, t_max=6)
    >>> half = cp.simulate_etch(params, rng=1, options=MechanicsOptions(sliding_trust=0.25))
    >>> bool(half.converged.all())
    True
    """
    if not isinstance(params, Params):
        raise ParameterError(f"params: expected a condperc Params, got {type(params).__name__}")
    options = resolve_options(options)
    snapshots = _snapshot_times(params, times)
    steps = _step_times(params, snapshots)
    gen = np.random.default_rng(rng)
    n = params.n_wires
    s = gen.uniform(1.0 - params.length_spread, 1.0, n)
    model = ArrayModel(params, s, options)
    u = np.zeros((n, 2))
    bundles = Bundles(model.fixed, options)
    contacts = ContactLog()
    nt = snapshots.size
    disp = np.zeros((nt, n, 2))
    residual = np.zeros(nt)
    min_gap = np.zeros(nt)
    iterations = np.zeros(nt, np.int64)
    converged = np.zeros(nt, bool)
    snap_index = {round(float(x), 12): k for k, x in enumerate(snapshots)}
    iters = 0
    ok = True
    bar = None
    model.update_list(u, force=True)
    history: list[tuple[float, np.ndarray]] = []  # the last two equilibria on a smooth path
    t_done = 0.0  # etch time of the last equilibrium
    done = 0  # etch steps done
    saver = None
    outputs = dict(disp=disp, residual=residual, min_gap=min_gap, iterations=iterations,
                   converged=converged)  # the snapshot records, filled in place
    if checkpoint is not None:
        saver = _EtchCheckpoint(Path(checkpoint), params, s, snapshots, options)
        resumed = saver.resume(model, u, bundles, contacts, gen, outputs)
        if resumed is not None:
            done, t_done, iters, ok, history = resumed
    if progress:
        bar = tqdm(total=steps.size, initial=done, desc="etch", unit="step")
    for t in steps[done:]:
        model.set_time(t)
        guess = None
        if len(history) == 2:
            # secant predictor along the smooth equilibrium path (fixed wires stay put)
            (ta, ua), (tb, ub) = history
            guess = ub + (ub - ua) * ((t - tb) / (tb - ta))
            if not _gaps_ok(model, guess, bundles, contacts):
                guess = None
        ncont = len(contacts)
        # the state of the last completed step, to checkpoint on Ctrl-C (the
        # step itself changes u, the bundles, the log and the generator in place)
        last = _SavedState(t_done, u, bundles, contacts, gen, ncont) if (
            saver is not None and done > 0) else None
        try:
            info = _advance(model, u, bundles, contacts, gen, params.relax_tolerance, t_done,
                            float(t), params.contact_time_resolution, guess)
        except BaseException as exc:
            failed = isinstance(exc, ConvergenceError)
            if last is not None and (failed or _interrupted(exc)):
                last.restore(model, u, bundles, contacts, gen)
                saver.save(done, t_done, iters, ok, history, model, u, bundles, contacts, gen,
                           outputs)
                if failed:  # the step can be repeated from the file, to look into it
                    raise ConvergenceError(
                        f"{exc}; the state before the step to t = {float(t):g} is saved in "
                        f"{saver.path} (the same call resumes there)") from None
            raise
        t_done = float(t)
        history = [] if len(contacts) != ncont else [*history[-1:], (float(t), u.copy())]
        iters += info.iterations
        ok &= info.converged
        key = round(float(t), 12)
        if key in snap_index:
            k = snap_index[key]
            disp[k] = u * model.g0
            residual[k] = info.residual * model.force_unit()
            min_gap[k] = _min_gap(model, u) * model.g0
            iterations[k] = iters
            converged[k] = ok
            iters = 0
        done += 1
        if bar is not None:
            bar.update(1)
        if saver is not None and saver.due(checkpoint_interval) and done < steps.size:
            saver.save(done, t_done, iters, ok, history, model, u, bundles, contacts, gen,
                       outputs)
    if bar is not None:
        bar.close()
    if saver is not None:
        saver.remove()
    ci, cj, ct = _log_arrays(contacts)
    return EtchRun(rows=params.rows, cols=params.cols, boundary=params.boundary,
                   contacts=Contacts(ci, cj, ct), times=snapshots, params=params,
                   length_factors=s, displacements=disp, residual=residual,
                   min_gap=min_gap, iterations=iterations, converged=converged,
                   options=options)


def _interrupted(exc: BaseException) -> bool:
    """Whether ``exc`` is a Ctrl-C (numba reports one met in a kernel as a SystemError)."""
    while exc is not None:
        if isinstance(exc, KeyboardInterrupt):
            return True
        if not isinstance(exc, SystemError):
            return False
        exc = exc.__cause__ or exc.__context__
    return False


class _SavedState:
    """The state of the etch at one etch time, in memory, to return to.

    Holds the contacts formed after the first ``base`` of the log, so that
    a later state (with more contacts) can be returned to as well as an
    earlier one.
    """

    def __init__(self, t: float, u: np.ndarray, bundles: Bundles, contacts: ContactLog,
                 gen: np.random.Generator, base: int):
        self.t = t
        self.u = u.copy()
        self.bundles = bundles.state()
        self.base = base
        self.items = contacts.items[base:]
        self.tangents = [contacts.tangents.get((i, j)) for i, j, _ in self.items]
        self.rng = gen.bit_generator.state

    @property
    def n_contacts(self) -> int:
        return self.base + len(self.items)

    def restore(self, model: ArrayModel, u: np.ndarray, bundles: Bundles,
                contacts: ContactLog, gen: np.random.Generator) -> None:
        u[:] = self.u
        bundles.restore(self.bundles)
        contacts.truncate(self.base)
        for (i, j, t_on), tangent in zip(self.items, self.tangents, strict=True):
            contacts.add(i, j, t_on, tangent)
        gen.bit_generator.state = self.rng
        model.set_time(self.t)
        model.update_list(u)


def _advance(model: ArrayModel, u: np.ndarray, bundles: Bundles, contacts: ContactLog,
             gen: np.random.Generator, tol: float, t_prev: float, t: float,
             resolution: float, guess: np.ndarray | None = None) -> RelaxInfo:
    """Relax from the equilibrium at ``t_prev`` to etch time ``t``.

    ``guess``: where to start the relaxation at ``t`` (the predictor), if
    not from the equilibrium at ``t_prev``.  Returns the last relaxation's
    :class:`RelaxInfo`, with the iterations of all of them and
    ``converged`` only if each one converged.

    With ``resolution`` 0 this is one relaxation at ``t``, and contacts that
    form in it are timed ``t``.  Otherwise, when contacts form, the step is
    bisected: the state returns to the last equilibrium without them and is
    relaxed at the midpoint, until the first time at which they form is
    known to within ``resolution``; the snap (and the cascade it sets off)
    is taken at that time, which ``t_on`` records, and the etch goes on
    from there to ``t``, timing each later snap of the step the same way.
    The bisection assumes that an equilibrium that exists at some time
    existed at every earlier one (a snap is a fold of the equilibrium
    path).  Just past a fold the relaxation slows down critically; a
    midpoint where it does not converge counts as "snapped by then", and
    the snap is taken at the earliest time that converged, so near such
    points ``t_on`` can be later than the fold by more than ``resolution``.
    A midpoint's budget is ``options.midpoint_iterations`` (at least a
    fifth of a full relaxation's per-wire budget): one that does not
    converge counts as snapping (critical slowing down just past a fold),
    and costs no more.
    """
    total = RelaxInfo(converged=True)

    def relax_at(at: float, budget: int | None = None, probe: bool = False) -> None:
        model.set_time(at)
        info = _RELAX[model.params.contact_model](model, u, bundles, at, contacts, gen, tol,
                                                  budget=budget, stop_at_contact=probe)
        total.iterations += info.iterations
        if not probe:  # a probe stops at its first contact, unconverged by design
            total.converged &= info.converged
            total.residual = info.residual

    base = len(contacts)
    while True:
        before = _SavedState(t_prev, u, bundles, contacts, gen, base) if resolution else None
        if guess is not None:
            u[:] = guess
            guess = None
        relax_at(t)
        if before is None or len(contacts) == before.n_contacts or t - t_prev <= resolution:
            return total
        # invariant: ``before`` is the equilibrium at lo without the snap's
        # contacts, a contact forms when relaxing from it at hi, and the snap
        # happens by ``bound`` (<= hi).  A midpoint only asks whether a
        # contact forms (the relaxation stops at the first one).
        lo, hi, bound = t_prev, t, t
        after = _SavedState(t, u, bundles, contacts, gen, base)  # converged at t
        opts = model.options
        budget = max(opts.midpoint_iterations, opts.iterations_per_wire * model.n // 5)
        while bound - lo > resolution:
            mid = 0.5 * (lo + bound)
            before.restore(model, u, bundles, contacts, gen)
            try:
                relax_at(mid, budget, probe=True)
            except ConvergenceError:  # no equilibrium near the fold yet: snapping
                bound = mid
                continue
            if len(contacts) > before.n_contacts:
                hi = bound = mid
            else:
                lo = mid
                before = _SavedState(lo, u, bundles, contacts, gen, base)
        if hi < t:  # the snap and its cascade at hi, relaxed in full
            before.restore(model, u, bundles, contacts, gen)
            try:
                relax_at(hi)
            except ConvergenceError:  # pragma: no cover - keep the state at t
                hi = t
        if hi >= t:
            after.restore(model, u, bundles, contacts, gen)
            return total
        t_prev = hi


class _EtchCheckpoint:
    """The state of an unfinished etch on disk (npz, no pickle), for resuming."""

    FORMAT = "condperc.etch-checkpoint"

    def __init__(self, path: Path, params: Params, s: np.ndarray, snapshots: np.ndarray,
                 options: MechanicsOptions = DEFAULT_OPTIONS):
        self.path, self.params, self.s, self.snapshots = path, params, s, snapshots
        self.options = options
        self._last = time.monotonic()

    def due(self, interval: float) -> bool:
        return time.monotonic() - self._last >= interval

    def _load(self):
        """The saved state, None if there is none; refuses one of another etch."""
        if not self.path.exists():
            return None
        try:
            with np.load(self.path, allow_pickle=False) as z:
                state = {k: z[k] for k in z.files}
        except (OSError, ValueError, zipfile.BadZipFile) as exc:
            raise InputFileError(f"{self.path}: not a readable etch checkpoint ({exc})") from None
        if str(state.get("format", "")) != self.FORMAT:
            raise InputFileError(f"{self.path}: not an etch checkpoint")
        # a checkpoint without options was written with the defaults
        options = (MechanicsOptions.from_json(str(state["options_json"]))
                   if "options_json" in state else DEFAULT_OPTIONS)
        same = (json.loads(str(state["params_json"])) == self.params.to_dict()
                and np.array_equal(state["length_factors"], self.s)
                and np.array_equal(state["snapshots"], self.snapshots)
                and options == self.options)
        if not same:
            raise InputFileError(f"{self.path}: a checkpoint of another etch (parameters, "
                                 "seed, snapshot times or solver options differ); remove "
                                 "it or choose another file")
        return state

    def save(self, done, t_done, iters, ok, history, model, u, bundles, contacts, gen,
             outputs) -> None:
        label, size, fixed, members = bundles.state()
        roots = np.array(sorted(members) if members else [], dtype=np.int64)
        lists = [np.asarray(members[r], dtype=np.int64) for r in roots.tolist()]
        ci, cj, ct = _log_arrays(contacts)
        tangents = np.array([contacts.tangents.get((i, j), (np.nan, np.nan))
                             for i, j, _ in contacts.items], dtype=float).reshape(-1, 2)
        arrays = dict(
            format=np.array(self.FORMAT), params_json=np.array(json.dumps(
                self.params.to_dict(), sort_keys=True)),
            options_json=np.array(self.options.to_json()),
            length_factors=self.s, snapshots=self.snapshots,
            done=np.array(done), t_done=np.array(t_done), iters=np.array(iters),
            ok=np.array(ok), u=u, label=label, size=size, fixed=fixed,
            has_members=np.array(members is not None), member_roots=roots,
            member_counts=np.array([m.size for m in lists], dtype=np.int64),
            member_wires=np.concatenate(lists) if lists else np.empty(0, np.int64),
            contact_i=ci, contact_j=cj, contact_t=ct, contact_tangent=tangents,
            rng_state=np.array(json.dumps(gen.bit_generator.state)),
            list_pi=model.pi, list_pj=model.pj, list_u=model._list_u,
            history_t=np.array([h[0] for h in history], dtype=float),
            history_u=np.array([h[1] for h in history]).reshape(len(history), *u.shape),
            **outputs,
        )
        atomic_write_npz(self.path, arrays)
        self._last = time.monotonic()

    def resume(self, model, u, bundles, contacts, gen, outputs):
        """Put the saved state into the etch's objects (in place).

        Returns ``(steps done, t_done, iterations since the last snapshot,
        converged so far, predictor history)``, or None without a checkpoint.
        """
        state = self._load()
        if state is None:
            return None
        restore_state(state, model, u, bundles, contacts, gen)
        for name, out in outputs.items():
            out[:] = state[name]
        history = [(float(t), x.copy()) for t, x in zip(state["history_t"], state["history_u"],
                                                         strict=True)]
        return (int(state["done"]), float(state["t_done"]), int(state["iters"]),
                bool(state["ok"]), history)

    def remove(self) -> None:
        self.path.unlink(missing_ok=True)


def restore_state(state: dict, model: ArrayModel, u: np.ndarray, bundles: Bundles,
                  contacts: ContactLog, gen: np.random.Generator) -> None:
    """Put the saved state of an etch into its objects, in place.

    ``state`` holds the arrays of an etch checkpoint (:class:`_EtchCheckpoint`):
    the displacements ``u``, the bundles (``label``, ``size``; ``fixed`` and
    the member lists are optional), the contacts (``contact_i``, ``_j``,
    ``_t``; ``contact_tangent`` optional, absent before contact friction),
    the generator's ``rng_state`` and the neighbour list (``list_pi``,
    ``list_pj``, ``list_u``).  The list is put back as it was, not rebuilt:
    a rebuilt list orders the pair sums differently, and the etch would take
    another path.
    """
    u[:] = state["u"]
    members = None
    if bool(state.get("has_members", False)):
        cuts = np.cumsum(state["member_counts"])[:-1]
        members = {int(r): m.tolist() for r, m in zip(
            state["member_roots"], np.split(state["member_wires"], cuts), strict=True)}
    bundles.restore((state["label"], state["size"], state.get("fixed", model.fixed), members))
    n_saved = state["contact_i"].size
    tangents = state.get("contact_tangent", np.full((n_saved, 2), np.nan))
    for i, j, t_on, tangent in zip(state["contact_i"].tolist(), state["contact_j"].tolist(),
                                   state["contact_t"].tolist(), tangents.tolist(),
                                   strict=True):
        contacts.add(i, j, t_on, None if np.isnan(tangent[0]) else tangent)
    gen.bit_generator.state = json.loads(str(state["rng_state"]))
    model.pi = np.ascontiguousarray(state["list_pi"], dtype=np.int64)
    model.pj = np.ascontiguousarray(state["list_pj"], dtype=np.int64)
    model._list_u = state["list_u"].copy()
    model._coef = None
    model._adjacency = None
    model.list_id += 1


def _gaps_ok(model: ArrayModel, u: np.ndarray, bundles: Bundles, contacts: ContactLog) -> bool:
    """True if no open gap is within twice the contact distance (a safe predictor).

    Open: between two bundles (welded), or not a contact (sliding).
    """
    model.update_list(u)
    gap = model.gaps(u)[0]
    if model.params.contact_model == "welded":
        lab = bundles.label
        open_ = lab[model.pi] != lab[model.pj]
    else:
        open_ = ~is_member(model.pi * model.n + model.pj, contacts.keys(model.n))
    return not np.any(open_ & (gap < 2.0 * model.d0))


def _min_gap(model: ArrayModel, u: np.ndarray) -> float:
    model.update_list(u)
    gap = model.gaps(u)[0]
    return float(gap.min()) if gap.size else np.inf
