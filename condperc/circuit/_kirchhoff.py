"""condperc's own sparse Kirchhoff solver for two-terminal resistor networks.

The pipeline (each step exact):

1. merge parallel resistors; find the connected components; if the
   electrodes are in different components the conductance is exactly 0;
2. keep only the biconnected block that carries current
   (:func:`._reduce.current_block`): dead ends and parts hanging from a
   single node are cut off;
3. dead-end, series and parallel reduction to a fixed point
   (:func:`._reduce.series_parallel`);
4. solve the reduced Laplacian, source at ``V`` and sink at 0, by sparse
   Cholesky with an AMD or nested-dissection ordering, by spectral PCG for
   nearly complete lattices, or by AMG-CG when very large (:mod:`._linalg`);
   when the block's conductances span more than
   ``SolverOptions.spread_limit``, where Cholesky's pivots and the potential
   differences next to the electrodes lose every digit, steps 3-6 are
   replaced by a star-mesh elimination in positive arithmetic
   (:mod:`._exact`), accurate at any ratio of resistances;
5. recover the potentials of the nodes removed in step 3 (each is an
   interpolation between two nodes kept longer), in reverse order of
   elimination, and give every node of a part cut off in step 2 the
   potential of the cut vertex it hangs from;
6. check Kirchhoff's current law on the original network.
"""

from __future__ import annotations

import numba
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .._deprecation import warn_deprecated
from .._errors import ConvergenceError
from ._exact import positive_elimination
from ._linalg import spd_solve
from ._network import ResistorNetwork
from ._options import SolverOptions, bias_voltage_of, resolve_options
from ._reduce import current_block, merge_parallel, series_parallel, undo_series
from ._solution import CircuitSolution, kcl_check

__all__ = ["kirchhoff_solve", "reduced_size"]


@numba.njit(cache=True)
def _assemble(m, lu, lv, g, pu, pv):  # pragma: no cover (jit)
    """CSR Laplacian of the unknowns (local indices >= 0) and its right-hand side.

    ``pu``/``pv`` are the potentials of the edge ends (used where that end
    is known).  Rows hold the diagonal first; the matrix is symmetric, so
    the same arrays are also its CSC form.
    """
    count = np.ones(m, np.int64)
    diag = np.zeros(m)
    b = np.zeros(m)
    for e in range(lu.size):
        a, c = lu[e], lv[e]
        if a >= 0:
            diag[a] += g[e]
            if c >= 0:
                count[a] += 1
                count[c] += 1
            else:
                b[a] += g[e] * pv[e]
        if c >= 0:
            diag[c] += g[e]
            if a < 0:
                b[c] += g[e] * pu[e]
    indptr = np.zeros(m + 1, np.int64)
    for i in range(m):
        indptr[i + 1] = indptr[i] + count[i]
    indices = np.empty(indptr[m], np.int64)
    data = np.empty(indptr[m])
    fill = indptr[:-1].copy()
    for i in range(m):
        indices[fill[i]] = i
        data[fill[i]] = diag[i]
        fill[i] += 1
    for e in range(lu.size):
        a, c = lu[e], lv[e]
        if a >= 0 and c >= 0:
            indices[fill[a]] = c
            data[fill[a]] = -g[e]
            fill[a] += 1
            indices[fill[c]] = a
            data[fill[c]] = -g[e]
            fill[c] += 1
    return indptr, indices, data, b


def _dirichlet_solve(n, u, v, g, known, phi, options, coords):
    """Fill ``phi`` on the nodes of ``u, v`` not in ``known`` (bool mask).

    Solves ``L_UU x = -L_UK phi_K`` for the unknown nodes U of the graph.
    Returns (number of unknowns, method used).
    """
    touched = np.zeros(n, dtype=bool)
    touched[u] = touched[v] = True
    unknown = touched & ~known
    idx = np.flatnonzero(unknown)
    if idx.size == 0:
        return 0, "exact"
    local = np.full(n, -1, dtype=np.int64)
    local[idx] = np.arange(idx.size)
    pk = np.where(known, phi, 0.0)
    indptr, indices, data, b = _assemble(idx.size, local[u], local[v], g, pk[u], pk[v])
    a = sp.csc_matrix((data, indices, indptr), shape=(idx.size, idx.size))
    a.has_canonical_format = False
    x, used = spd_solve(a, b, options=options,
                        coords=None if coords is None else coords[idx])
    phi[idx] = x
    return idx.size, used


def _lattice_coords(net, u, v):
    """Wire coordinates when the reduced network is still a lattice, else None.

    The geometric nested dissection only pays when the resistors join
    neighbouring sites (cut lines are then separators); series reduction of
    a sparse network makes long-range resistors, for which AMD is better.
    """
    if net.wire is None:
        return None
    if u.size > 20_000:  # a deterministic sample is enough to tell
        step = u.size // 10_000
        u, v = u[::step], v[::step]
    wu, wv = net.wire[u], net.wire[v]
    wires = (wu[:, 0] >= 0) & (wv[:, 0] >= 0)
    if not wires.any():
        return None
    step = np.abs(wu[wires] - wv[wires]).sum(axis=1)
    return net.wire if np.mean(step == 1) >= 0.95 else None


def _reduce(net: ResistorNetwork):
    """Steps 1-3: returns a dict describing the reduced problem."""
    n, s, k = net.n_nodes, net.source, net.sink
    u, v, g, indptr = merge_parallel(n, net.edges[:, 0], net.edges[:, 1], net.conductance,
                                     return_indptr=True)
    adj = sp.csr_matrix((g, v, indptr), shape=(n, n))
    _, comp = connected_components(adj, directed=False)
    out = dict(comp=comp, connected=bool(comp[s] == comp[k]))
    if not out["connected"]:
        return out
    inside = comp[u] == comp[s]
    u, v, g = u[inside], v[inside], g[inside]
    block = current_block(n, u, v, s, k)
    out["hanging"] = (u[~block], v[~block])
    ub, vb, gb = u[block], v[block], g[block]
    ur, vr, gr, steps = series_parallel(n, ub, vb, gb, (s, k))
    out.update(block=(ub, vb, gb), reduced=(ur, vr, gr), steps=steps)
    return out


def reduced_size(net: ResistorNetwork) -> dict[str, int]:
    """Sizes after each reduction step (for benchmarks and diagnostics).

    Returns a dict with ``nodes``, ``resistors``, ``block_resistors``,
    ``reduced_resistors`` and ``unknowns`` (size of the linear system).

    Parameters
    ----------
    net : ResistorNetwork

    Returns
    -------
    dict of str to int
        ``nodes``, ``resistors``, ``block_resistors`` (on some path between
        the electrodes), ``reduced_resistors`` (after series and parallel
        reduction) and ``unknowns`` (size of the linear system).

    Raises
    ------
    CondpercError
        Never for a ResistorNetwork: its arrays are checked when it is made.

    See Also
    --------
    kirchhoff_solve : solves the reduced system.

    Examples
    --------
    A chain of three unit resistors with a dead end at node 1: the dead end
    goes, the chain becomes one resistor, nothing is left to solve:

    >>> from condperc.circuit import ResistorNetwork, reduced_size
    >>> net = ResistorNetwork.from_edges([(0, 1), (1, 2), (2, 3), (1, 4)], 1.0, 0, 3)
    >>> reduced_size(net)
    {'nodes': 5, 'resistors': 4, 'block_resistors': 3, 'reduced_resistors': 1, 'unknowns': 0}
    """
    r = _reduce(net)
    out = dict(nodes=net.n_nodes, resistors=net.n_resistors)
    if not r["connected"]:
        return {**out, "block_resistors": 0, "reduced_resistors": 0, "unknowns": 0}
    ur, vr, _ = r["reduced"]
    nodes = np.unique(np.concatenate((ur, vr)))
    return {**out, "block_resistors": int(r["block"][0].size),
            "reduced_resistors": int(ur.size), "unknowns": max(int(nodes.size) - 2, 0)}


def _fill_hanging(phi, r, n, s, k) -> None:
    """Give every node of a part cut off in step 2 the potential of its cut vertex."""
    hu, hv = r["hanging"]
    if hu.size == 0:
        return
    in_block = np.zeros(n, dtype=bool)
    ub, vb, _ = r["block"]
    in_block[ub] = in_block[vb] = True
    in_block[[s, k]] = True
    adj = sp.coo_matrix((np.ones(hu.size), (hu, hv)), shape=(n, n))
    _, lab = connected_components(adj, directed=False)
    cut = np.flatnonzero(in_block)
    lab_phi = np.full(lab.max() + 1, np.nan)
    lab_phi[lab[cut]] = phi[cut]
    hang = np.zeros(n, dtype=bool)
    hang[hu] = hang[hv] = True
    hang &= ~in_block
    phi[hang] = lab_phi[lab[hang]]


def _exact_solve(net: ResistorNetwork, r: dict, voltage: float,
                 tolerance: float) -> CircuitSolution:
    """Steps 4-6 by positive elimination (:mod:`._exact`), for widely spread conductances.

    The conductance is the ``s-k`` conductance left after eliminating the
    block; branch currents come from the elimination's potential
    differences, and Kirchhoff's current law is checked relative to the
    largest of them.
    """
    n, s, k = net.n_nodes, net.source, net.sink
    ub, vb, gb = r["block"]
    in_block = np.zeros(n, dtype=bool)
    in_block[ub] = in_block[vb] = True
    eu, ev = net.edges[:, 0], net.edges[:, 1]
    # two blocks share at most one node: an edge with both ends in this one belongs to it
    inside = in_block[eu] & in_block[ev]
    conductance, nodes, pot, diff = positive_elimination(ub, vb, gb, s, k, voltage,
                                                         net.edges[inside])
    phi = np.full(n, np.nan)
    phi[nodes] = pot
    _fill_hanging(phi, r, n, s, k)
    currents = np.zeros(net.n_resistors)
    currents[inside] = net.conductance[inside] * diff
    net_out = np.bincount(eu, currents, n) - np.bincount(ev, currents, n)
    net_out[[s, k]] = 0.0
    residual = float(np.abs(net_out).max())
    scale = float(np.abs(currents).max())
    if not residual <= tolerance * scale:
        raise ConvergenceError(
            f"Kirchhoff current law residual {residual:.3g} A exceeds "
            f"{tolerance:g} of the largest branch current {scale:.3g} A")
    return CircuitSolution(conductance, conductance * voltage, voltage, phi, currents, residual,
                           "kirchhoff", "positive-elimination", int(nodes.size) - 2)


def kirchhoff_solve(net: ResistorNetwork, *args, bias_voltage: float | None = None,
                    options: SolverOptions | None = None,
                    method: str | None = None) -> CircuitSolution:
    """Solve ``net`` with condperc's sparse Kirchhoff solver.

    Parameters
    ----------
    net : ResistorNetwork
    bias_voltage : float, optional
        Potential of the source electrode (V); the sink is at 0.  Default
        ``Params.bias_voltage`` (0.1 V).
    options : SolverOptions, optional
        ``options.method`` picks the linear solver for the reduced
        Laplacian (see :class:`SolverOptions`); ``"auto"`` takes spectral
        PCG for nearly complete lattices, AMG-CG above
        ``options.amg_threshold`` unknowns, else CHOLMOD, qdldl or SuperLU,
        the first installed.
    method : str, optional
        Shorthand for ``options.replace(method=...)``.

    Returns
    -------
    CircuitSolution

    Raises
    ------
    BackendUnavailableError
        When the method asked for is not installed.
    ConvergenceError
        When the solution fails its Kirchhoff-current-law check.

    See Also
    --------
    solve : the dispatcher over both backends.

    Notes
    -----
    Complexity: O(n + M) for the reductions; the factorisation of the
    reduced Laplacian costs O(n_r^{3/2}) for a planar network of n_r
    unknowns with nested dissection (George 1973).  ``kirchhoff_solve(net,
    voltage)`` with the bias positional is the deprecated form.

    Examples
    --------
    >>> from condperc.circuit import ResistorNetwork, kirchhoff_solve
    >>> net = ResistorNetwork.from_edges([(0, 1), (1, 2), (0, 2)], 1.0, 0, 2)
    >>> kirchhoff_solve(net).conductance
    1.5
    """
    if args:
        if len(args) > 1:
            raise TypeError("kirchhoff_solve() takes 1 positional argument")
        warn_deprecated("kirchhoff_solve(net, voltage)", "kirchhoff_solve(net, bias_voltage=...)")
        bias_voltage = args[0]
    voltage = bias_voltage_of(bias_voltage)
    options = resolve_options(options, method=method)
    n, s, k = net.n_nodes, net.source, net.sink
    r = _reduce(net)
    phi = np.full(n, np.nan)
    comp = r["comp"]
    if not r["connected"]:
        phi[comp == comp[s]] = voltage
        phi[comp == comp[k]] = 0.0
        currents, _, residual, _ = kcl_check(net, phi, voltage,
                                             tolerance=options.kcl_tolerance)
        return CircuitSolution(0.0, 0.0, voltage, phi, currents, residual,
                               "kirchhoff", "no path", 0)
    gb = r["block"][2]
    if gb.size and float(gb.max()) > options.spread_limit * float(gb.min()):
        return _exact_solve(net, r, voltage, options.kcl_tolerance)
    known = np.zeros(n, dtype=bool)
    known[[s, k]] = True
    phi[s], phi[k] = voltage, 0.0
    ur, vr, gr = r["reduced"]
    coords = _lattice_coords(net, ur, vr)
    n_unknowns, used = _dirichlet_solve(n, ur, vr, gr, known, phi, options, coords)
    undo_series(phi, r["steps"])
    _fill_hanging(phi, r, n, s, k)
    currents, _, residual, _ = kcl_check(net, phi, voltage, tolerance=options.kcl_tolerance)
    # the current into the sink, summed over the reduced resistors that reach it: each
    # term is g * (phi - 0) with phi between 0 and V, so nothing cancels (at the source,
    # g * (V - phi) loses every digit when phi is within eps * V of V)
    at_sink = (ur == k) | (vr == k)
    other = np.where(ur[at_sink] == k, vr[at_sink], ur[at_sink])
    conductance = float(np.sum(gr[at_sink] * (phi[other] / voltage)))
    current = conductance * voltage  # a Python float: inf, not a warning, past 1.8e308
    return CircuitSolution(conductance, current, voltage, phi, currents, residual,
                           "kirchhoff", used, n_unknowns)
