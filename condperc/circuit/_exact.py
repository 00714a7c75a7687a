"""Conductance by elimination in positive arithmetic, accurate at any ratio of resistances.

Why a second solver
-------------------
A node potential close to the bias ``V`` is stored with an absolute error
of about ``eps * V``.  Where a tiny resistance meets a huge one (a 1 uOhm
electrode lead in series with 1 TOhm contacts), the potential difference
across the tiny resistance is far below that error, so a current computed
as ``g * (phi_a - phi_b)`` is noise, often exactly 0.  Cholesky has the same
problem inside the factorisation: the pivot ``d_i - g_ix**2 / d_x`` of a
node joined to an eliminated node by a very large conductance subtracts two
nearly equal numbers.

What this module does instead
-----------------------------
Gaussian elimination of a Laplacian is the star-mesh transform: removing
node ``x`` with neighbours ``j`` (conductances ``w_j``, total ``d``) joins
every pair of its neighbours by ``w_a * w_b / d``.  Done that way, with each
node's total conductance recomputed as the sum of its current conductances
(Grassmann, Taksar and Heyman 1985), every operation adds, multiplies or
divides positive numbers: the effective conductance between the electrodes,
the ``s-k`` conductance left when every other node is gone, has a relative
error of a few ``eps`` per elimination, whatever the spread of the
conductances.

The potentials come back by reverse substitution as weighted means,
``phi_x = sum_j (w_j / d) phi_j``, once with the source at ``V`` and once
with the sink at ``V`` (``psi = V - phi``), so each is accurate relative to
its own size near the electrode where it is small.  Branch currents come
from potential differences carried through the same recursion,
``phi_x - phi_j = sum_k (w_k / d) (phi_k - phi_j)``, never from a
subtraction of two potentials: each difference is a weighted mean of
differences between nodes eliminated later, down to ``phi_s - phi_k = V``.

Cost: the fill of a minimum-degree elimination, O(n^{3/2}) for a planar
network of n nodes, with a larger constant than CHOLMOD (one hash map per
node).  :func:`condperc.circuit.kirchhoff_solve` uses it when the
conductances of the current-carrying block span more than
:data:`SPREAD_LIMIT`.
"""

from __future__ import annotations

import heapq

import numba
import numpy as np
from numba import types
from numba.typed import Dict, List

__all__ = ["SPREAD_LIMIT", "positive_elimination"]

#: Ratio of the largest to the smallest conductance above which
#: :func:`condperc.circuit.kirchhoff_solve` solves by positive elimination
#: (Cholesky's relative error grows with this ratio times eps).
SPREAD_LIMIT = 1e6


@numba.njit(cache=True)
def _eliminate(m, u, v, g, s, k):  # pragma: no cover (jit)
    """Minimum-degree star-mesh elimination of every node but ``s`` and ``k``.

    Returns the order, per eliminated node its sorted neighbours, their
    conductances and the total, and the ``s-k`` conductance left at the end.
    """
    adj = List()
    for _ in range(m):
        adj.append(Dict.empty(key_type=types.int64, value_type=types.float64))
    for e in range(u.size):
        a, b = u[e], v[e]
        adj[a][b] = adj[a].get(b, 0.0) + g[e]
        adj[b][a] = adj[b].get(a, 0.0) + g[e]
    heap = [(np.int64(0), np.int64(0)) for _ in range(0)]
    for i in range(m):
        if i != s and i != k:
            heap.append((np.int64(len(adj[i])), np.int64(i)))
    heapq.heapify(heap)
    done = np.zeros(m, np.bool_)
    order = np.empty(max(m - 2, 0), np.int64)
    rec_nbr = List()
    rec_w = List()
    rec_d = np.empty(max(m - 2, 0))
    q = 0
    while heap:
        deg, x = heapq.heappop(heap)
        if done[x] or deg != len(adj[x]):
            continue
        nb = np.empty(deg, np.int64)
        wt = np.empty(deg)
        c = 0
        for key, val in adj[x].items():
            nb[c] = key
            wt[c] = val
            c += 1
        perm = np.argsort(nb)
        nb = nb[perm]
        wt = wt[perm]
        d = 0.0
        for c in range(deg):
            d += wt[c]
        for c in range(deg):
            adj[nb[c]].pop(x)
        for a in range(deg):
            fa = wt[a] / d
            da = adj[nb[a]]
            for b in range(a + 1, deg):
                w = wt[b] * fa  # w_a w_b / d without overflow: fa <= 1
                da[nb[b]] = da.get(nb[b], 0.0) + w
                db = adj[nb[b]]
                db[nb[a]] = db.get(nb[a], 0.0) + w
        adj[x].clear()
        done[x] = True
        order[q] = x
        rec_nbr.append(nb)
        rec_w.append(wt)
        rec_d[q] = d
        q += 1
        for c in range(deg):
            y = nb[c]
            if y != s and y != k:
                heapq.heappush(heap, (np.int64(len(adj[y])), y))
    return order[:q], rec_nbr, rec_w, rec_d[:q], adj[s].get(k, 0.0)


@numba.njit(cache=True)
def _difference(a, b, pos, rec_nbr, rec_delta, s, voltage):  # pragma: no cover (jit)
    """``phi_a - phi_b`` for two nodes joined by an edge of the elimination graph."""
    pa, pb = pos[a], pos[b]
    if pa < 0 and pb < 0:
        return voltage if a == s else -voltage
    if pb < 0 or (pa >= 0 and pa < pb):
        nb = rec_nbr[pa]
        return rec_delta[pa][np.searchsorted(nb, b)]
    nb = rec_nbr[pb]
    return -rec_delta[pb][np.searchsorted(nb, a)]


@numba.njit(cache=True)
def _substitute(m, order, rec_nbr, rec_w, rec_d, s, k, voltage):  # pragma: no cover (jit)
    """Potentials (from both electrodes) and the differences across each recorded edge."""
    pos = np.full(m, -1, np.int64)
    for q in range(order.size):
        pos[order[q]] = q
    phi = np.zeros(m)
    psi = np.zeros(m)
    phi[s], psi[k] = voltage, voltage
    rec_delta = List()
    for q in range(order.size):
        rec_delta.append(np.zeros(rec_nbr[q].size))
    for q in range(order.size - 1, -1, -1):
        x, nb, wt, d = order[q], rec_nbr[q], rec_w[q], rec_d[q]
        fp = 0.0
        fs = 0.0
        for c in range(nb.size):
            f = wt[c] / d
            fp += f * phi[nb[c]]
            fs += f * psi[nb[c]]
        phi[x], psi[x] = fp, fs
        delta = rec_delta[q]
        for j in range(nb.size):
            acc = 0.0
            for c in range(nb.size):
                if c != j:
                    acc += (wt[c] / d) * _difference(nb[c], nb[j], pos, rec_nbr, rec_delta,
                                                     s, voltage)
            delta[j] = acc
    return phi, psi, pos, rec_delta


@numba.njit(cache=True)
def _edge_currents(u, v, g, pos, rec_nbr, rec_delta, s, voltage):  # pragma: no cover (jit)
    out = np.empty(u.size)
    for e in range(u.size):
        out[e] = g[e] * _difference(u[e], v[e], pos, rec_nbr, rec_delta, s, voltage)
    return out


def positive_elimination(u: np.ndarray, v: np.ndarray, g: np.ndarray, source: int, sink: int,
                         voltage: float, edges: np.ndarray):
    """Conductance, potentials and branch currents of a connected network, accurately.

    Parameters
    ----------
    u, v, g : ndarray
        The resistors (no self-loops; parallel ones allowed) of a network in
        which ``source`` and ``sink`` are connected; node numbers are any
        non-negative integers.
    source, sink : int
    voltage : float
        Potential of the source; the sink is at 0.
    edges : ndarray of int64, shape (M, 2)
        Node pairs whose currents are wanted (each joined by a resistor of
        ``u, v`` or both electrodes).

    Returns
    -------
    conductance : float
        Between source and sink (S).
    nodes : ndarray of int64
        The nodes of ``u, v`` (sorted).
    potentials : ndarray of float64
        Their potentials, each taken from whichever of the two
        substitutions (source at ``voltage`` or sink at ``voltage``) is
        nearer to 0 there.
    differences : ndarray of float64, shape (M,)
        ``phi[edges[:, 0]] - phi[edges[:, 1]]``, from the difference
        recursion (multiply by the conductances for the currents).
    """
    nodes, inv = np.unique(np.concatenate((u, v, [source, sink])), return_inverse=True)
    lu, lv = inv[:u.size].astype(np.int64), inv[u.size:2 * u.size].astype(np.int64)
    ls, lk = int(inv[-2]), int(inv[-1])
    m = nodes.size
    order, rec_nbr, rec_w, rec_d, conductance = _eliminate(
        m, lu, lv, np.ascontiguousarray(g, np.float64), ls, lk)
    phi, psi, pos, rec_delta = _substitute(m, order, rec_nbr, rec_w, rec_d, ls, lk,
                                           float(voltage))
    potentials = np.where(np.abs(psi) < np.abs(phi), voltage - psi, phi)
    eu = np.searchsorted(nodes, edges[:, 0]).astype(np.int64)
    ev = np.searchsorted(nodes, edges[:, 1]).astype(np.int64)
    differences = _edge_currents(eu, ev, np.ones(eu.size), pos, rec_nbr, rec_delta, ls,
                                 float(voltage))
    return float(conductance), nodes, potentials, differences
