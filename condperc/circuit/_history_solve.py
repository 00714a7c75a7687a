"""G(t): the conductance of a contact history over the etch, reusing work between times."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse as sp

from .._deprecation import warn_deprecated
from .._errors import CondpercError
from ..units import format_si
from ._dispatch import BACKENDS, solve
from ._kirchhoff import _assemble, _lattice_coords
from ._layouts import measure
from ._linalg import spd_solve
from ._network import _default_params, build_network, contact_resistances
from ._options import SolverOptions, bias_voltage_of, resolve_options
from ._reduce import current_block, merge_parallel, series_parallel

__all__ = ["ConductanceCurve", "conductance_history", "etch_steps", "step_times"]


@numba.njit(cache=True)
def _first_joining_contact(n, eu, ev, cu, cv, source, sink):  # pragma: no cover (jit)
    """Smallest m such that the electrode links plus contacts [:m] join source and sink.

    Union-find with path halving; returns -1 if even all contacts do not.
    """
    parent = np.arange(n)

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for e in range(eu.size):
        a, b = find(eu[e]), find(ev[e])
        if a != b:
            parent[a] = b
    if find(source) == find(sink):
        return 0
    for e in range(cu.size):
        a, b = find(cu[e]), find(cv[e])
        if a != b:
            parent[a] = b
            if find(source) == find(sink):
                return e + 1
    return -1


def _layout_history(history, t, params, backend, rng, options) -> tuple[np.ndarray, int]:
    """G(t) of a four-point or van der Pauw layout: one measurement per time.

    Times with the same contacts share one measurement unless wire
    resistance (which depends on t) is on.
    """
    resist = contact_resistances(history, params, rng=rng)
    flat = t.ravel()
    counts = np.searchsorted(history.contacts.t_on, flat, side="right")
    out = np.zeros(flat.size)
    cache: dict[int, float] = {}
    reuse = not (params.wire_resistance or params.tunnelling)
    for idx, (time, m) in enumerate(zip(flat, counts, strict=True)):
        if reuse and m in cache:
            out[idx] = cache[m]
            continue
        out[idx] = measure(history, time, params, resistances=resist, backend=backend,
                           options=options).conductance
        if reuse:
            cache[m] = out[idx]
    return out.reshape(t.shape), len(cache) if reuse else flat.size


def step_times(history) -> np.ndarray:
    """Every etch step of ``history``: what ``times="steps"`` means.

    For an etch run (a history with ``params``, e.g. from
    :func:`condperc.mechanics.simulate_etch`): every multiple of
    ``params.dt`` up to the last snapshot, and the snapshots (the times the
    mechanics relaxed the array at; contacts form between them at their
    bisected times).  For other histories: their snapshot times.

    Parameters
    ----------
    history : ContactHistory
        An etch run, or any history with snapshot times.

    Returns
    -------
    ndarray of float64
        The etch times, increasing.

    Raises
    ------
    CondpercError
        When the history has no snapshot times (e.g. a random bond history).

    See Also
    --------
    conductance_history : ``times="steps"`` solves at these times.
    etch_steps : the grid of an etch run.

    Examples
    --------
    >>> import condperc
    >>> from condperc.circuit import step_times
    >>> step_times(condperc.ContactHistory(2, 2, times=[0.5, 1.0])).tolist()
    [0.5, 1.0]
    """
    snaps = np.asarray(getattr(history, "times", ()), dtype=np.float64).ravel()
    if snaps.size == 0:
        raise CondpercError('times="steps": the history has no snapshot times; '
                            "pass the etch times as an array")
    params = getattr(history, "params", None)
    dt = getattr(params, "dt", None)
    if dt is None:
        return snaps
    return etch_steps(float(dt), snaps)


def etch_steps(dt: float, snapshots: np.ndarray) -> np.ndarray:
    """Multiples of ``dt`` up to the last snapshot (rounded to 1e-12), and the snapshots.

    Parameters
    ----------
    dt : float
        The etch step.
    snapshots : array_like of float
        Snapshot times, increasing; the last one ends the grid.

    Returns
    -------
    ndarray of float64
        The sorted union of the steps and the snapshots.

    Raises
    ------
    CondpercError
        For no snapshot, a non-finite one, or a step that is not positive.

    See Also
    --------
    step_times : the grid of a history.

    Examples
    --------
    >>> from condperc.circuit import etch_steps
    >>> etch_steps(0.5, [1.0, 1.75]).tolist()
    [0.5, 1.0, 1.5, 1.75]
    """
    snapshots = np.asarray(snapshots, dtype=np.float64).ravel()
    if snapshots.size == 0 or not np.all(np.isfinite(snapshots)):
        raise CondpercError("snapshots: at least one finite snapshot time is needed")
    if not (np.isfinite(dt) and dt > 0):
        raise CondpercError(f"dt: must be a positive etch step, got {dt!r}")
    n = int(np.floor(float(snapshots[-1]) / dt + 1e-9))
    steps = np.round(dt * np.arange(1, n + 1), 12)
    return np.union1d(steps, snapshots)


@dataclass(frozen=True, eq=False)
class ConductanceCurve:
    """G(t) of a contact history: the result of :func:`conductance_history`.

    Attributes
    ----------
    times : ndarray of float64
        Etch times (etch-time units), as asked for.
    conductance : ndarray of float64
        G (S) between the electrodes at each time, ``background_conductance``
        included; exactly 0 before the electrodes are joined.
    bias_voltage : float
        Bias (V) for :attr:`current`.
    backend : str
        ``"kirchhoff"`` or ``"ngspice"``.
    n_solves : int
        Linear systems solved; the other times were known without a solve
        (no path yet, the same contacts, or no new contact on the
        current-carrying block).

    See Also
    --------
    conductance_history : makes one.
    TransientCurrent : the same curve from one ngspice transient run.

    Examples
    --------
    >>> import condperc
    >>> from condperc.circuit import conductance_history
    >>> hist = condperc.ContactHistory(1, 3, condperc.Contacts([0, 1], [1, 2], [1.0, 2.0]))
    >>> p = condperc.preset("paper", rows=1, cols=3, electrode_resistance=0.0,
    ...                     wire_resistance=False)
    >>> curve = conductance_history(hist, times=[1.5, 2.5], params=p)
    >>> curve.conductance.tolist(), curve.current.tolist(), curve.n_solves
    ([0.0, 0.005], [0.0, 0.0005], 1)
    """

    times: np.ndarray
    conductance: np.ndarray
    bias_voltage: float
    backend: str
    n_solves: int

    @property
    def current(self) -> np.ndarray:
        """I(t) = V G(t) (A) at :attr:`bias_voltage`."""
        return self.bias_voltage * self.conductance

    def __len__(self) -> int:
        return int(self.times.size)

    def __repr__(self) -> str:
        g = self.conductance
        last = format_si(float(g.ravel()[-1]), "S") if g.size else "-"
        return (f"ConductanceCurve({g.size} times, G(t_last) = {last}, "
                f"{self.n_solves} solves, {self.backend})")

    def to_dataframe(self):
        """A :class:`pandas.DataFrame` indexed by ``t``: ``conductance_S`` and ``current_A``."""
        import pandas as pd  # heavy (0.4 s): loaded by the first table, not with condperc

        return pd.DataFrame({"conductance_S": self.conductance.ravel(),
                             "current_A": self.current.ravel()},
                            index=pd.Index(self.times.ravel(), name="t"))

    def to_xarray(self):
        """The same as :meth:`to_dataframe`, as an :class:`xarray.Dataset` over ``t``."""
        ds = self.to_dataframe().to_xarray()
        ds["conductance_S"].attrs.update(units="S", long_name="conductance between the "
                                         "electrodes")
        ds["current_A"].attrs.update(units="A", long_name=f"current at {self.bias_voltage:g} V")
        ds.attrs.update(bias_voltage_V=self.bias_voltage, backend=self.backend)
        return ds


def _block_conductance(net, ub, vb, gb, options) -> float | None:
    """G of the current-carrying block ``ub, vb, gb`` of ``net`` at 1 V.

    The steps of :func:`condperc.circuit.kirchhoff_solve` that G needs
    (parallel and series reduction, one solve of the reduced Laplacian, the
    current into the sink), without the potentials of the whole network.
    None when the conductances span more than ``options.spread_limit`` or
    the reduced system's residual is not at round-off: the caller then
    solves the whole network.
    """
    n, s, k = net.n_nodes, net.source, net.sink
    if gb.size and float(gb.max()) > options.spread_limit * float(gb.min()):
        return None
    u, v, g = merge_parallel(n, ub, vb, gb)
    ur, vr, gr, _ = series_parallel(n, u, v, g, (s, k))
    touched = np.zeros(n, dtype=bool)
    touched[ur] = touched[vr] = True
    touched[[s, k]] = False
    idx = np.flatnonzero(touched)
    phi = np.zeros(n)
    phi[s] = 1.0
    if idx.size:
        local = np.full(n, -1, dtype=np.int64)
        local[idx] = np.arange(idx.size)
        pk = phi.copy()
        indptr, indices, data, b = _assemble(idx.size, local[ur], local[vr], gr, pk[ur], pk[vr])
        a = sp.csc_matrix((data, indices, indptr), shape=(idx.size, idx.size))
        coords = _lattice_coords(net, ur, vr)
        x, _ = spd_solve(a, b, options=options, coords=None if coords is None else coords[idx])
        # Kirchhoff's current law at the reduced nodes, relative to the current the
        # best-connected node would draw across the whole bias (as kcl_check does)
        if not float(np.abs(a @ x - b).max()) <= options.kcl_tolerance * float(data.max()):
            return None
        phi[idx] = x
    at_sink = (ur == k) | (vr == k)
    other = np.where(ur[at_sink] == k, vr[at_sink], ur[at_sink])
    return float(np.sum(gr[at_sink] * phi[other]))


def _edges_history(history, flat, params, backend, rng, options) -> tuple[np.ndarray, int]:
    """G at the times ``flat`` (1-D) for bus-bar electrodes, without background."""
    resist = contact_resistances(history, params, rng=rng)
    out = np.zeros(flat.size)
    if flat.size == 0:
        return out, 0
    counts = np.searchsorted(history.contacts.t_on, flat, side="right")
    # electrode links, and every contact mapped onto the network's nodes
    c = history.contacts
    t_before = float(c.t_on[0]) - 1.0 if len(c) else 0.0
    net0 = build_network(history, t_before, params, resistances=resist)  # no contacts
    node_of = np.concatenate((net0.node_of_wire, [net0.source, net0.sink]))
    m_join = _first_joining_contact(
        net0.n_nodes, net0.edges[:, 0], net0.edges[:, 1],
        node_of[c.i], node_of[c.j], net0.source, net0.sink)
    if params.tunnelling:
        # tunnel conductances join the electrodes before any contact does and
        # change with every snapshot: solve every time
        m_join = 0
    elif m_join < 0:
        return out, 0
    # without wire resistance (which grows with t) or tunnelling, G changes only
    # when the current-carrying block gains a resistor
    fixed_links = not (params.wire_resistance or params.tunnelling)
    lean = backend == "kirchhoff" and not params.tunnelling
    order = np.argsort(flat, kind="stable")
    n_solves = 0
    last_m, last_block, last_g = -1, -1, 0.0
    for idx in order:
        time, m = float(flat[idx]), int(counts[idx])
        if m < m_join:
            continue
        if fixed_links and m == last_m:
            out[idx] = last_g
            continue
        net = build_network(history, time, params, resistances=resist)
        g = None
        if lean:
            u, v = net.edges[:, 0], net.edges[:, 1]
            block = current_block(net.n_nodes, u, v, net.source, net.sink)
            size = int(np.count_nonzero(block))
            if fixed_links and size == last_block:
                g = last_g  # the same block: the same reduced network
            else:
                g = _block_conductance(net, u[block], v[block], net.conductance[block], options)
                n_solves += 1
            last_block = size
        if g is None:
            g = solve(net, backend=backend, options=options).conductance
            n_solves += 1
        out[idx] = g
        last_m, last_g = m, g
    return out, n_solves


def _conductance(history, times, params, backend, rng, options):
    """G at ``times`` (any shape) and the number of solves."""
    if isinstance(times, str):
        if times != "steps":
            raise CondpercError(f'times: an array of etch times or "steps", got {times!r}')
        times = step_times(history)
    t = np.asarray(times, dtype=np.float64)
    if not np.all(np.isfinite(t)):
        raise CondpercError("times: must be finite")
    if backend not in BACKENDS:
        raise CondpercError(f"backend: must be one of {', '.join(BACKENDS)}, got {backend!r}")
    background = float(params.background_conductance)
    if background > 0:
        # the leakage is in parallel with the array: solve the array alone and add it
        array = dataclasses.replace(params, background_conductance=0.0)
        g, n = _conductance(history, t, array, backend, rng, options)[1:]
        return t, background + g, n
    if params.electrodes != "edges":
        g, n = _layout_history(history, t, params, backend, rng, options)
        return t, g, n
    g, n = _edges_history(history, t.ravel(), params, backend, rng, options)
    return t, g.reshape(t.shape), n


def conductance_history(history, *args, times="steps", params=None,
                        backend: str = "kirchhoff", rng=None, bias_voltage: float | None = None,
                        options: SolverOptions | None = None, method: str | None = None):
    """The conductance G(t) between the electrodes at each of ``times``.

    Parameters
    ----------
    history : ContactHistory
        A contact history (not periodic).
    times : array_like of float or "steps"
        Etch times, any shape; ``"steps"`` (the default) is every snapshot
        of the history (:func:`step_times`: every etch step of a
        :func:`condperc.mechanics.simulate_etch` run).
    params : Params, optional
        Electrical parameters (default: ``history.params`` if present, else
        the paper preset).
    backend : {"kirchhoff", "ngspice"}
    rng : int or numpy.random.Generator, optional
        Seed of the contact-resistance draws; drawn once for the whole
        history, so each contact keeps its resistance at every time.
    bias_voltage : float, optional
        Bias (V) for the curve's current (default ``params.bias_voltage``).
    options : SolverOptions, optional
        Solver method and tolerances.
    method : str, optional
        Shorthand for ``options.replace(method=...)``.

    Returns
    -------
    ConductanceCurve
        ``.conductance`` has the shape of ``times``: G(t) in siemens,
        ``background_conductance`` included (it is the whole of G before
        the array conducts).  For ``electrodes = "four_point"`` or
        ``"van_der_pauw"`` the layout's conductance
        (:func:`condperc.circuit.measure`): I / V_sense, or 1 / R_s.

    Raises
    ------
    CondpercError
        For non-finite times, ``"steps"`` on a history without snapshots,
        an unknown backend, or a periodic history.

    See Also
    --------
    solve : one network at one time.
    ngspice_transient : the same curve from one ngspice transient run.

    Notes
    -----
    Each value is the conductance a fresh :func:`solve` of
    ``build_network(history, t, params)`` gives, to round-off; the work
    shared between times is what makes a curve at every etch step cost a
    few solves:

    * the contact resistances are drawn once;
    * one union-find pass over the sorted contacts finds the first contact
      that joins the electrodes: every earlier time is exactly 0 without a
      network;
    * times with the same contacts (and no wire resistance, which grows
      with t, or tunnelling) are solved once;
    * a new contact that does not extend the current-carrying block (a dead
      end, a dangling cluster, a loop hanging from one node: the block is
      the biconnected component of the network plus a virtual edge
      source-sink, found by one depth-first search) leaves G exactly
      unchanged: without wire resistance such times are not solved;
    * otherwise only the block is reduced and solved, and only G is
      computed (no potentials of the whole network, no branch currents).

    ``conductance_history(history, times, params, backend)`` with positional
    options is the deprecated form of condperc 0.1: it warns and returns the
    bare array of conductances.

    Examples
    --------
    Two wires in one row, touching from t = 1 on, between the bus bars:

    >>> import condperc
    >>> from condperc.circuit import conductance_history
    >>> hist = condperc.ContactHistory(1, 2, condperc.Contacts([0], [1], [1.0]))
    >>> p = condperc.preset("paper", rows=1, cols=2, electrode_resistance=0.0,
    ...                     wire_resistance=False)
    >>> curve = conductance_history(hist, times=[0.5, 1.0, 2.0], params=p)
    >>> curve.conductance * p.contact_resistance
    array([0., 1., 1.])
    """
    legacy = bool(args)
    if legacy:
        if len(args) > 3:
            raise TypeError("conductance_history() takes at most 4 positional arguments")
        warn_deprecated("conductance_history(history, times, params, backend) with positional "
                        "options", "conductance_history(history, times=..., params=...), "
                        "which returns a ConductanceCurve")
        times = args[0]
        if len(args) > 1:
            params = args[1]
        if len(args) > 2:
            backend = args[2]
    params = _default_params(history, params)
    opts = resolve_options(options, method=method)
    t, g, n = _conductance(history, times, params, backend, rng, opts)
    if legacy:
        return g
    return ConductanceCurve(t, g, bias_voltage_of(bias_voltage, params), backend, n)
