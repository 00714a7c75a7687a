"""Numba kernels of the percolation analysis (trusting their input).

One incremental union-find sweep (Newman & Ziff, PRL 85, 4104, 2000) adds
contacts in the order given and, at each requested stop, reads off the
cluster statistics from counters kept up to date at every merge.  The
public functions in :mod:`condperc.percolation._stats` and
:mod:`condperc.percolation._history` validate the input and call
:func:`sweep`.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["sweep"]

# Boundary flags of a cluster: which sides of the array it touches.
_LEFT, _RIGHT, _TOP, _BOTTOM = 1, 2, 4, 8
_HORIZONTAL = _LEFT | _RIGHT
_VERTICAL = _TOP | _BOTTOM


@numba.njit(cache=True, nogil=True)
def _find(parent, x):
    # Path halving: every other node on the path points to its grandparent.
    while parent[x] != x:
        parent[x] = parent[parent[x]]
        x = parent[x]
    return x


@numba.njit(cache=True, nogil=True)
def _bond_slot(a, b, rows, cols, periodic):
    """Slot in [0, 2*rows*cols) of the lattice bond (a, b), or -1 if none."""
    if a > b:
        a, b = b, a
    ra, ca = a // cols, a % cols
    rb, cb = b // cols, b % cols
    if ra == rb:
        d = cb - ca
        if d == 1:
            return ra * cols + ca
        if periodic and cols > 2 and d == cols - 1:
            return ra * cols + cb
        return -1
    if ca == cb:
        n = rows * cols
        d = rb - ra
        if d == 1:
            return n + ra * cols + ca
        if periodic and rows > 2 and d == rows - 1:
            return n + rb * cols + ca
    return -1


@numba.njit(cache=True, nogil=True)
def sweep(rows, cols, i, j, stops, periodic):
    """Add contacts ``(i[e], j[e])`` in order; record statistics at each stop.

    Parameters
    ----------
    rows, cols : int
    i, j : int64 arrays, shape (M,)
        Node indices in ``[0, rows*cols)`` (any order within a pair; self
        pairs and duplicates are harmless).
    stops : int64 array, shape (T,)
        Non-decreasing numbers of contacts present at each stop.
    periodic : bool
        Count wrap-around pairs as lattice bonds; no side flags (no spanning).

    Returns
    -------
    counters : int64 array, shape (T, 8)
        Per stop: n_clusters, largest, spanning mass, number of horizontally
        spanning clusters, number of vertically spanning clusters, sum of s
        and of s**2 over the clusters that do not span horizontally, number
        of distinct lattice bonds in contact.
    hist_ptr : int64 array, shape (T + 1,)
    hist : int64 array, shape (K, 3)
        Rows ``hist[hist_ptr[k]:hist_ptr[k+1]]`` are (size, number of
        clusters of that size, how many of them span horizontally) at stop
        ``k``, sizes increasing.
    """
    n = rows * cols
    parent = np.arange(n)
    size = np.ones(n, np.int64)
    flags = np.zeros(n, np.int8)
    if not periodic:
        for k in range(n):
            r = k // cols
            c = k - r * cols
            f = 0
            if c == 0:
                f |= _LEFT
            if c == cols - 1:
                f |= _RIGHT
            if r == 0:
                f |= _TOP
            if r == rows - 1:
                f |= _BOTTOM
            flags[k] = f
    count_all = np.zeros(n + 1, np.int64)
    count_span = np.zeros(n + 1, np.int64)
    count_all[1] = n
    n_hspan = 0
    n_vspan = 0
    for k in range(n):
        if flags[k] & _HORIZONTAL == _HORIZONTAL:
            n_hspan += 1
        if flags[k] & _VERTICAL == _VERTICAL:
            n_vspan += 1
    count_span[1] = n_hspan
    span_mass = n_hspan
    sum_s = n - n_hspan
    sum_s2 = n - n_hspan
    n_clusters = n
    largest = 1
    n_bonds_on = 0
    seen = np.zeros(2 * n, np.bool_)

    n_distinct = 1  # distinct cluster sizes present (at most sqrt(2n): they sum to n)
    n_stops = stops.size
    counters = np.empty((n_stops, 8), np.int64)
    hist = np.empty((max(16, 4 * n_stops), 3), np.int64)  # grown by doubling
    hist_ptr = np.zeros(n_stops + 1, np.int64)
    e = 0
    for s in range(n_stops):
        stop = stops[s]
        while e < stop:
            a = i[e]
            b = j[e]
            e += 1
            slot = _bond_slot(a, b, rows, cols, periodic)
            if slot >= 0 and not seen[slot]:
                seen[slot] = True
                n_bonds_on += 1
            ra = _find(parent, a)
            rb = _find(parent, b)
            if ra == rb:
                continue
            if size[ra] < size[rb]:
                ra, rb = rb, ra
            sa = size[ra]
            sb = size[rb]
            fa = flags[ra]
            fb = flags[rb]
            # Remove the two old clusters from the counters ...
            count_all[sa] -= 1
            if count_all[sa] == 0:
                n_distinct -= 1
            count_all[sb] -= 1
            if count_all[sb] == 0:
                n_distinct -= 1
            if fa & _HORIZONTAL == _HORIZONTAL:
                count_span[sa] -= 1
                span_mass -= sa
                n_hspan -= 1
            else:
                sum_s -= sa
                sum_s2 -= sa * sa
            if fb & _HORIZONTAL == _HORIZONTAL:
                count_span[sb] -= 1
                span_mass -= sb
                n_hspan -= 1
            else:
                sum_s -= sb
                sum_s2 -= sb * sb
            if fa & _VERTICAL == _VERTICAL:
                n_vspan -= 1
            if fb & _VERTICAL == _VERTICAL:
                n_vspan -= 1
            # ... merge (union by size) and add the new one.
            sm = sa + sb
            fm = fa | fb
            parent[rb] = ra
            size[ra] = sm
            flags[ra] = fm
            count_all[sm] += 1
            if count_all[sm] == 1:
                n_distinct += 1
            if fm & _HORIZONTAL == _HORIZONTAL:
                count_span[sm] += 1
                span_mass += sm
                n_hspan += 1
            else:
                sum_s += sm
                sum_s2 += sm * sm
            if fm & _VERTICAL == _VERTICAL:
                n_vspan += 1
            n_clusters -= 1
            if sm > largest:
                largest = sm
        counters[s, 0] = n_clusters
        counters[s, 1] = largest
        counters[s, 2] = span_mass
        counters[s, 3] = n_hspan
        counters[s, 4] = n_vspan
        counters[s, 5] = sum_s
        counters[s, 6] = sum_s2
        counters[s, 7] = n_bonds_on
        h = hist_ptr[s]
        if h + n_distinct > hist.shape[0]:
            grown = np.empty((max(2 * hist.shape[0], h + n_distinct), 3), np.int64)
            grown[:h] = hist[:h]
            hist = grown
        # Every size but the largest lies below it: scan up to the
        # second-largest size only, then add the largest.
        found = 0
        sz = 1
        while found < n_distinct - 1:
            if count_all[sz] > 0:
                hist[h, 0] = sz
                hist[h, 1] = count_all[sz]
                hist[h, 2] = count_span[sz]
                h += 1
                found += 1
            sz += 1
        hist[h, 0] = largest
        hist[h, 1] = count_all[largest]
        hist[h, 2] = count_span[largest]
        hist_ptr[s + 1] = h + 1
    return counters, hist_ptr, hist[: hist_ptr[n_stops]].copy()
