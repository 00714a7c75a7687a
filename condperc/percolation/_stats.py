"""Cluster statistics of one contact graph."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._kernels import sweep
from ._random import n_lattice_bonds
from ._validation import check_boundary, check_edges, check_shape

__all__ = ["ClusterStats", "cluster_stats"]


@dataclass(frozen=True)
class ClusterStats:
    """Percolation statistics of the contact graph of a ``rows x cols`` array.

    Attributes
    ----------
    spans : bool
        Some cluster contains a wire of column 0 and a wire of column
        ``cols - 1`` (the paper's "spanned the full horizontal distance").
        NaN when the boundary is periodic (spanning is not defined there).
    spans_vertical : bool
        Some cluster contains a wire of row 0 and a wire of row ``rows - 1``
        (NaN when periodic).
    largest : int
        Number of wires in the largest cluster.
    n_clusters : int
        Number of clusters; an isolated wire is a cluster of size 1.
    mean_size : float
        The mean cluster size S = sum(s**2) / sum(s) over the clusters that
        do not span horizontally (Stauffer & Aharony); 0.0 when every wire
        is in a spanning cluster.  With a periodic boundary no cluster
        spans, so the sums run over all clusters.
    strength : float
        Number of wires in horizontally spanning clusters divided by
        ``rows * cols`` (the strength P∞ of the spanning cluster; NaN when
        periodic).
    p_contact : float
        Number of distinct nearest-neighbour lattice pairs in contact
        divided by the number of such pairs, ``rows*(cols-1) + cols*(rows-1)``
        (with a periodic boundary the wrap-around pairs are lattice pairs
        too).  NaN for a 1 x 1 array, which has no lattice pairs.

    See Also
    --------
    cluster_stats : Makes one.
    HistoryStats : The same over a whole contact history.

    Examples
    --------
    >>> import condperc as cp
    >>> s = cp.cluster_stats([[0, 1], [1, 2]], 2, 3)   # the first row joined
    >>> s.spans, s.largest, s.n_clusters
    (True, 3, 4)
    """

    spans: bool
    spans_vertical: bool
    largest: int
    n_clusters: int
    mean_size: float
    strength: float
    p_contact: float


def _from_counters(c: np.ndarray, rows: int, cols: int, periodic: bool) -> ClusterStats:
    """Build a :class:`ClusterStats` from one row of :func:`sweep` counters."""
    n = rows * cols
    n_bonds = n_lattice_bonds(rows, cols, periodic)
    sum_s, sum_s2 = int(c[5]), int(c[6])
    return ClusterStats(
        spans=float("nan") if periodic else bool(c[3] > 0),
        spans_vertical=float("nan") if periodic else bool(c[4] > 0),
        largest=int(c[1]),
        n_clusters=int(c[0]),
        mean_size=sum_s2 / sum_s if sum_s > 0 else 0.0,
        strength=float("nan") if periodic else int(c[2]) / n,
        p_contact=int(c[7]) / n_bonds if n_bonds else float("nan"),
    )


def cluster_stats(edges, rows: int, cols: int, *, boundary: str = "rigid") -> ClusterStats:
    """Cluster statistics of the contact graph of a ``rows x cols`` wire array.

    Parameters
    ----------
    edges : array_like of int, shape (M, 2)
        Contacts as pairs of wire indices; wire ``(r, c)`` is ``r*cols + c``.
        Reversed and repeated pairs are the same contact.  Pairs that are
        not lattice neighbours (diagonal or longer contacts) join clusters
        but do not count towards ``p_contact``.
    rows, cols : int
        Array size.
    boundary : {"rigid", "free", "periodic"}, optional
        Only ``"periodic"`` changes the result: wrap-around pairs are
        lattice bonds and spanning is not defined (``spans``,
        ``spans_vertical`` and ``strength`` are NaN).

    Returns
    -------
    ClusterStats
        See :class:`ClusterStats` for the definition of each field.

    Raises
    ------
    CondpercError
        If ``rows`` or ``cols`` is not a positive integer, ``edges`` is not
        an (M, 2) array of whole numbers, holds NaN, a wire index out of
        range, or a pair joining a wire to itself.

    See Also
    --------
    condperc.percolation.history_stats : the same statistics at many times
        in one pass.

    Notes
    -----
    One union-find pass (union by size, path halving) over the contacts:
    O(N + M α(N)) time and O(N) memory for N = rows*cols wires.

    Examples
    --------
    >>> import condperc as cp
    >>> s = cp.cluster_stats([[0, 1], [1, 2]], rows=2, cols=3)
    >>> s.spans, s.largest, s.n_clusters, s.p_contact
    (True, 3, 4, 0.2857142857142857)
    >>> s.mean_size  # three isolated wires remain: (1 + 1 + 1) / 3
    1.0
    """
    rows, cols = check_shape(rows, cols)
    periodic = check_boundary(boundary) == "periodic"
    e = check_edges(edges, rows * cols)

    i, j = e[:, 0].copy(), e[:, 1].copy()
    # Read-only like the arrays of a ContactHistory: one compiled signature.
    i.setflags(write=False)
    j.setflags(write=False)
    counters, _, _ = sweep(rows, cols, i, j, np.array([len(e)], np.int64), periodic)
    return _from_counters(counters[0], rows, cols, periodic)
