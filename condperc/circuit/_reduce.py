"""Exact reductions of a two-terminal resistor network before the solve.

Three reductions leave the current between the electrodes unchanged:

1. Parts not connected to both electrodes carry no current (islands, and
   everything when the electrodes are disconnected).
2. Parts hanging from a single node carry no current (dead ends, and loops
   or whole clusters joined to the rest through one cut vertex).  What
   remains is the biconnected block that contains the virtual edge
   source-sink: the edges that lie on some simple path between the
   electrodes.
3. Series and parallel reduction: resistors between the same two nodes
   add their conductances; a chain of nodes of degree 2 becomes one
   resistor whose resistance is the sum along the chain.

The eliminated potentials are recovered exactly afterwards (see
:mod:`._kirchhoff`).
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["current_block", "merge_parallel", "series_parallel", "undo_series"]


@numba.njit(cache=True)
def _merge_sorted(n, lo, hi, g):  # pragma: no cover (jit)
    """Counting sort by ``lo``, insertion sort by ``hi`` within a row, sum duplicates."""
    indptr = np.zeros(n + 1, np.int64)
    for e in range(lo.size):
        indptr[lo[e] + 1] += 1
    for i in range(n):
        indptr[i + 1] += indptr[i]
    fill = indptr[:-1].copy()
    col = np.empty(lo.size, np.int64)
    val = np.empty(lo.size)
    for e in range(lo.size):
        q = fill[lo[e]]
        col[q] = hi[e]
        val[q] = g[e]
        fill[lo[e]] += 1
    out_ptr = np.zeros(n + 1, np.int64)
    k = 0
    for i in range(n):
        start = indptr[i]
        stop = indptr[i + 1]
        for a in range(start + 1, stop):  # rows are short: insertion sort
            c, x = col[a], val[a]
            b = a - 1
            while b >= start and col[b] > c:
                col[b + 1] = col[b]
                val[b + 1] = val[b]
                b -= 1
            col[b + 1] = c
            val[b + 1] = x
        row_start = k
        for a in range(start, stop):
            if k > row_start and col[k - 1] == col[a]:
                val[k - 1] += val[a]
            else:
                col[k] = col[a]
                val[k] = val[a]
                k += 1
        out_ptr[i + 1] = k
    return out_ptr, col[:k].copy(), val[:k].copy()


def merge_parallel(n: int, u: np.ndarray, v: np.ndarray, g: np.ndarray, *,
                   return_indptr: bool = False):
    """Sum the conductances of resistors between the same two nodes.

    Returns ``(u, v, g)`` with ``u < v``, one row per node pair, sorted by
    ``(u, v)`` (and, with ``return_indptr``, the CSR row pointer of that
    upper-triangular pattern).  Self-loops (``u == v``) are dropped: they
    carry no current.  O(n + M).
    """
    lo, hi = np.minimum(u, v), np.maximum(u, v)
    keep = lo != hi
    indptr, col, val = _merge_sorted(n, lo[keep].astype(np.int64), hi[keep].astype(np.int64),
                                     np.asarray(g, np.float64)[keep])
    rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
    if return_indptr:
        return rows, col, val, indptr
    return rows, col, val


@numba.njit(cache=True)
def _csr(n, u, v, ids):  # pragma: no cover (jit)
    """Symmetric CSR adjacency (indptr, neighbour, edge id) by counting sort."""
    indptr = np.zeros(n + 1, np.int64)
    for e in range(u.size):
        indptr[u[e] + 1] += 1
        indptr[v[e] + 1] += 1
    for i in range(n):
        indptr[i + 1] += indptr[i]
    fill = indptr[:-1].copy()
    nbr = np.empty(2 * u.size, np.int64)
    eid = np.empty(2 * u.size, np.int64)
    for e in range(u.size):
        a, b = u[e], v[e]
        nbr[fill[a]] = b
        eid[fill[a]] = ids[e]
        fill[a] += 1
        nbr[fill[b]] = a
        eid[fill[b]] = ids[e]
        fill[b] += 1
    return indptr, nbr, eid


@numba.njit(cache=True)
def _block_of_virtual_edge(n, indptr, nbr, eid, start, virtual):  # pragma: no cover (jit)
    """Mark the edges of the biconnected block that contains edge ``virtual``.

    Iterative Hopcroft-Tarjan from ``start`` over a CSR adjacency whose
    entries carry edge ids.  Returns a boolean mask over edge ids.
    """
    n_edges = virtual + 1
    disc = np.full(n, -1, np.int64)
    low = np.zeros(n, np.int64)
    st_node = np.empty(n, np.int64)
    st_pe = np.empty(n, np.int64)
    st_it = np.empty(n, np.int64)
    estack = np.empty(n_edges, np.int64)
    comp = np.full(n_edges, -1, np.int64)
    top = 0
    etop = 0
    clock = 0
    n_comp = 0
    st_node[0] = start
    st_pe[0] = -1
    st_it[0] = indptr[start]
    disc[start] = 0
    low[start] = 0
    while top >= 0:
        v = st_node[top]
        it = st_it[top]
        if it < indptr[v + 1]:
            st_it[top] = it + 1
            w = nbr[it]
            e = eid[it]
            if e == st_pe[top]:
                continue
            if disc[w] == -1:
                estack[etop] = e
                etop += 1
                clock += 1
                disc[w] = clock
                low[w] = clock
                top += 1
                st_node[top] = w
                st_pe[top] = e
                st_it[top] = indptr[w]
            elif disc[w] < disc[v]:
                estack[etop] = e
                etop += 1
                if disc[w] < low[v]:
                    low[v] = disc[w]
        else:
            pe = st_pe[top]
            top -= 1
            if top >= 0:
                u = st_node[top]
                if low[v] < low[u]:
                    low[u] = low[v]
                if low[v] >= disc[u]:
                    while etop > 0:
                        etop -= 1
                        f = estack[etop]
                        comp[f] = n_comp
                        if f == pe:
                            break
                    n_comp += 1
    target = comp[virtual]
    out = np.zeros(n_edges - 1, np.bool_)
    for f in range(n_edges - 1):
        out[f] = comp[f] == target and target >= 0
    return out


def current_block(n: int, u: np.ndarray, v: np.ndarray, source: int, sink: int) -> np.ndarray:
    """Mask of the resistors that lie on some simple path between the electrodes.

    Parameters
    ----------
    n : int
        Number of nodes.
    u, v : ndarray of int64
        Resistor end nodes (no self-loops); source and sink must be
        connected.
    source, sink : int

    Returns
    -------
    ndarray of bool
        True for the resistors of the biconnected block of the graph plus a
        virtual edge ``source-sink`` that contains that edge.  Every other
        resistor carries no current for any conductances.

    Notes
    -----
    Complexity O(n + M) (one depth-first search).
    """
    m = u.size
    uu = np.concatenate((u, [source])).astype(np.int64)
    vv = np.concatenate((v, [sink])).astype(np.int64)
    indptr, nbr, eid = _csr(n, uu, vv, np.arange(m + 1, dtype=np.int64))
    return _block_of_virtual_edge(n, indptr, nbr, eid, source, m)


@numba.njit(cache=True)
def _reduce_sequential(n, u, v, g, s, k):  # pragma: no cover (jit)
    """Dead-end, series and parallel reduction with a work queue.

    Half-edge ``2e`` (``2e + 1``) of edge ``e`` sits in the adjacency list
    of ``u[e]`` (``v[e]``); lists are singly linked and dead half-edges are
    unlinked when met.  Returns the surviving edges and the eliminations in
    order: ``phi[node] = phi[a] + frac (phi[b] - phi[a])``.
    """
    m = u.size
    cap = m + n
    eu = np.empty(cap, np.int64)
    ev = np.empty(cap, np.int64)
    eg = np.empty(cap, np.float64)
    alive = np.zeros(cap, np.bool_)
    head = np.full(n, -1, np.int64)
    nxt = np.full(2 * cap, -1, np.int64)
    deg = np.zeros(n, np.int64)
    for e in range(m):
        eu[e] = u[e]
        ev[e] = v[e]
        eg[e] = g[e]
        alive[e] = True
        nxt[2 * e] = head[u[e]]
        head[u[e]] = 2 * e
        nxt[2 * e + 1] = head[v[e]]
        head[v[e]] = 2 * e + 1
        deg[u[e]] += 1
        deg[v[e]] += 1
    n_edges = m
    queue = np.empty(n + 2 * cap, np.int64)
    qt = 0
    for i in range(n):
        if i != s and i != k and (deg[i] == 1 or deg[i] == 2):
            queue[qt] = i
            qt += 1
    removed = np.zeros(n, np.bool_)
    el_node = np.empty(n, np.int64)
    el_a = np.empty(n, np.int64)
    el_b = np.empty(n, np.int64)
    el_f = np.empty(n, np.float64)
    n_el = 0
    found = np.empty(2, np.int64)
    qh = 0
    while qh < qt:
        x = queue[qh]
        qh += 1
        if removed[x] or deg[x] > 2 or deg[x] == 0:
            continue
        # collect the live edges of x, unlinking dead half-edges
        cnt = 0
        prev = -1
        h = head[x]
        while h >= 0:
            e = h >> 1
            if not alive[e]:
                if prev < 0:
                    head[x] = nxt[h]
                else:
                    nxt[prev] = nxt[h]
                h = nxt[h]
                continue
            if cnt < 2:
                found[cnt] = e
            cnt += 1
            prev = h
            h = nxt[h]
        if cnt == 1:
            e1 = found[0]
            a = ev[e1] if eu[e1] == x else eu[e1]
            alive[e1] = False
            deg[a] -= 1
            deg[x] = 0
            removed[x] = True
            el_node[n_el] = x
            el_a[n_el] = a
            el_b[n_el] = a
            el_f[n_el] = 0.0
            n_el += 1
            if a != s and a != k and (deg[a] == 1 or deg[a] == 2):
                queue[qt] = a
                qt += 1
            continue
        e1 = found[0]
        e2 = found[1]
        a = ev[e1] if eu[e1] == x else eu[e1]
        b = ev[e2] if eu[e2] == x else eu[e2]
        r1 = 1.0 / eg[e1]
        r2 = 1.0 / eg[e2]
        alive[e1] = False
        alive[e2] = False
        removed[x] = True
        deg[x] = 0
        el_node[n_el] = x
        el_a[n_el] = a
        el_b[n_el] = b
        el_f[n_el] = r1 / (r1 + r2)
        n_el += 1
        if a == b:  # two parallel resistors to one node: a dead end
            deg[a] -= 2
            el_f[n_el - 1] = 0.0
        else:
            deg[a] -= 1
            deg[b] -= 1
            gnew = 1.0 / (r1 + r2)
            # is there already a resistor a-b?  scan the shorter list
            y, z = (a, b) if deg[a] <= deg[b] else (b, a)
            hit = -1
            prev = -1
            h = head[y]
            while h >= 0:
                e = h >> 1
                if not alive[e]:
                    if prev < 0:
                        head[y] = nxt[h]
                    else:
                        nxt[prev] = nxt[h]
                    h = nxt[h]
                    continue
                other = ev[e] if eu[e] == y else eu[e]
                if other == z:
                    hit = e
                    break
                prev = h
                h = nxt[h]
            if hit >= 0:
                eg[hit] += gnew
            else:
                e = n_edges
                n_edges += 1
                eu[e] = a
                ev[e] = b
                eg[e] = gnew
                alive[e] = True
                nxt[2 * e] = head[a]
                head[a] = 2 * e
                nxt[2 * e + 1] = head[b]
                head[b] = 2 * e + 1
                deg[a] += 1
                deg[b] += 1
        for y in (a, b):
            if y != s and y != k and not removed[y] and (deg[y] == 1 or deg[y] == 2):
                queue[qt] = y
                qt += 1
    keep = alive[:n_edges]
    return (eu[:n_edges][keep], ev[:n_edges][keep], eg[:n_edges][keep],
            el_node[:n_el], el_a[:n_el], el_b[:n_el], el_f[:n_el])


@numba.njit(cache=True)
def _undo(phi, node, a, b, frac):  # pragma: no cover (jit)
    for q in range(node.size - 1, -1, -1):
        pa = phi[a[q]]
        phi[node[q]] = pa + frac[q] * (phi[b[q]] - pa)


def series_parallel(n: int, u: np.ndarray, v: np.ndarray, g: np.ndarray,
                    terminals: tuple[int, int]):
    """Dead-end, series and parallel reduction to a fixed point.

    Parameters
    ----------
    n : int
        Number of nodes.
    u, v, g : ndarray
        Resistors (node pairs and conductances), parallel ones merged
        (see :func:`merge_parallel`).
    terminals : (int, int)
        Nodes that are never eliminated (the electrodes).

    Returns
    -------
    u, v, g : ndarray
        The reduced network, without parallel resistors.
    steps : tuple of ndarray
        The eliminations in order, ``(node, a, b, frac)``: once the
        potentials of the reduced network are known, :func:`undo_series`
        sets ``phi[node] = phi[a] + frac * (phi[b] - phi[a])`` in reverse
        order.

    Notes
    -----
    A work queue holds the nodes of degree 1 or 2 (other than the
    terminals).  A node of degree 1 is a dead end and is dropped (it takes
    its neighbour's potential); a node of degree 2 between ``a`` and ``b``
    is replaced by one resistor ``a-b`` of the series resistance, added to
    an existing ``a-b`` resistor if there is one (parallel reduction),
    after which ``a`` and ``b`` are queued again if their degree fell to 2
    or 1.  Each elimination costs O(1) amortised plus a scan of the
    shorter adjacency list: O(n + M) in practice.
    """
    s, k = terminals
    ur, vr, gr, *steps = _reduce_sequential(
        n, np.ascontiguousarray(u, np.int64), np.ascontiguousarray(v, np.int64),
        np.ascontiguousarray(g, np.float64), s, k)
    return ur, vr, gr, tuple(steps)


def undo_series(phi: np.ndarray, steps) -> None:
    """Fill the potentials of the nodes eliminated by :func:`series_parallel`."""
    node, a, b, frac = steps
    _undo(phi, node, a, b, frac)
