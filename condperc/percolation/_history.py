"""Cluster statistics over a whole contact history, in one pass."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._errors import CondpercError
from .._history import ContactHistory
from ._kernels import sweep
from ._random import n_lattice_bonds
from ._stats import ClusterStats
from ._validation import check_history, check_times

__all__ = ["HistoryStats", "history_stats"]


def _readonly(a) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class HistoryStats:
    """Cluster statistics of a contact history at a sequence of times.

    Each statistic is an array over ``times`` whose element ``k`` equals the
    field of the same name of
    ``cluster_stats(history.edges(times[k]), rows, cols)``; see
    :class:`ClusterStats` for the definitions.

    Attributes
    ----------
    times : ndarray of float64, shape (T,)
        The times, in the order requested.
    rows, cols : int
        Array size.
    boundary : str
        Boundary of the history.  When ``"periodic"``, spanning is not
        defined and ``spans``, ``spans_vertical`` and ``strength`` are
        float arrays of NaN.
    spans, spans_vertical : ndarray of bool, shape (T,)
    largest, n_clusters : ndarray of int64, shape (T,)
    mean_size, strength, p_contact : ndarray of float64, shape (T,)
    n_contacts : ndarray of int64, shape (T,)
        Number of contact events present (``t_on <= t``), duplicates included.
    size_ptr : ndarray of int64, shape (T + 1,)
    size_table : ndarray of int64, shape (K, 3)
        The cluster-size distribution at every time, in compressed form:
        rows ``size_table[size_ptr[k]:size_ptr[k+1]]`` are (cluster size
        s, number of clusters of size s, how many of those span
        horizontally) at ``times[k]``, by increasing s.  Use
        :meth:`cluster_sizes` or :meth:`size_distribution`.

    See Also
    --------
    history_stats : Makes one.
    ClusterStats : The statistics at one time.

    Examples
    --------
    >>> import condperc as cp
    >>> h = cp.percolation.random_bond_history(8, 9, rng=1)
    >>> cp.percolation.history_stats(h, [0.5])
    HistoryStats(8x9, 1 times t = 0.5..0.5, spans at 1 of 1 times, largest cluster 48 at t = 0.5)
    """

    times: np.ndarray
    rows: int
    cols: int
    boundary: str
    spans: np.ndarray
    spans_vertical: np.ndarray
    largest: np.ndarray
    n_clusters: np.ndarray
    mean_size: np.ndarray
    strength: np.ndarray
    p_contact: np.ndarray
    n_contacts: np.ndarray
    size_ptr: np.ndarray
    size_table: np.ndarray

    def __repr__(self) -> str:
        """One line: size, times, at how many of them a cluster spans, the largest cluster."""
        t = self.times
        if not t.size:
            return f"HistoryStats({self.rows}x{self.cols}, no times)"
        spans = ("spanning undefined (periodic)" if self.boundary == "periodic" else
                 f"spans at {int(np.count_nonzero(self.spans))} of {t.size} times")
        return (f"HistoryStats({self.rows}x{self.cols}, {t.size} times t = {t[0]:g}..{t[-1]:g}, "
                f"{spans}, largest cluster {int(self.largest[-1])} at t = {t[-1]:g})")

    _COLUMNS = ("spans", "spans_vertical", "largest", "n_clusters", "mean_size", "strength",
                "p_contact", "n_contacts")

    def to_dataframe(self):
        """A :class:`pandas.DataFrame`, one row per time: ``t`` and each statistic."""
        import pandas as pd  # lazy: keeps `import condperc` fast

        return pd.DataFrame({"t": self.times, **{c: getattr(self, c) for c in self._COLUMNS}})

    def to_xarray(self):
        """An :class:`xarray.Dataset` of the statistics over dimension ``t``."""
        import xarray as xr  # lazy: keeps `import condperc` fast

        return xr.Dataset({c: ("t", np.asarray(getattr(self, c))) for c in self._COLUMNS},
                          coords={"t": ("t", self.times, {"long_name": "etch time"})},
                          attrs=dict(rows=self.rows, cols=self.cols, boundary=self.boundary))

    def __len__(self) -> int:
        return int(self.times.size)

    def at(self, k: int) -> ClusterStats:
        """The statistics at ``times[k]`` as a :class:`ClusterStats`."""
        k = self._index(k)
        return ClusterStats(
            spans=self._scalar(self.spans[k]),
            spans_vertical=self._scalar(self.spans_vertical[k]),
            largest=int(self.largest[k]),
            n_clusters=int(self.n_clusters[k]),
            mean_size=float(self.mean_size[k]),
            strength=float(self.strength[k]),
            p_contact=float(self.p_contact[k]),
        )

    def cluster_sizes(self, k: int, *, spanning: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Cluster sizes present at ``times[k]`` and how many clusters have each.

        Parameters
        ----------
        k : int
            Index into ``times``.
        spanning : bool, optional
            Whether to count the horizontally spanning clusters (default
            True).  With ``spanning=False`` the distribution is that of
            the clusters entering ``mean_size``.

        Returns
        -------
        sizes, counts : ndarray of int64
            ``counts[m]`` clusters have ``sizes[m]`` wires; sizes increase
            and every count is positive.  ``(sizes * counts).sum()`` is
            ``rows * cols`` when ``spanning`` is True.
        """
        k = self._index(k)
        block = self.size_table[self.size_ptr[k] : self.size_ptr[k + 1]]
        counts = block[:, 1] if spanning else block[:, 1] - block[:, 2]
        keep = counts > 0
        return block[keep, 0].copy(), counts[keep].copy()

    def size_distribution(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The cluster-number density n_s at ``times[k]``.

        Returns ``(sizes, n_s)`` with ``n_s`` the number of non-spanning
        clusters of each size per wire (Stauffer & Aharony's n_s), so
        that ``mean_size == (s**2 * n_s).sum() / (s * n_s).sum()``.
        """
        sizes, counts = self.cluster_sizes(k, spanning=False)
        return sizes, counts / (self.rows * self.cols)

    def _index(self, k) -> int:
        n = len(self)
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not -n <= k < n:
            raise CondpercError(f"k: must be an index into {n} times, got {k!r}")
        return int(k) % n

    @staticmethod
    def _scalar(v):
        return float(v) if np.isnan(v) else bool(v)


def history_stats(history: ContactHistory, times=None) -> HistoryStats:
    """Cluster statistics of a contact history at many times, in one pass.

    Parameters
    ----------
    history : ContactHistory
        Any contact history: an :class:`~condperc.EtchRun` from the
        mechanics, a random bond history from
        :func:`random_bond_history`, or one built by hand.
    times : array_like of float, optional
        Times at which to report, in any order (repeats allowed); a contact
        is present at ``t`` when ``t_on <= t``.  Default: ``history.times``.

    Returns
    -------
    HistoryStats
        Arrays over ``times`` equal, element by element and exactly, to
        what :func:`cluster_stats` gives for each snapshot, plus the
        cluster-size distribution at each time.

    Raises
    ------
    CondpercError
        If ``history`` is not a ContactHistory or ``times`` is not a 1-D
        array of finite numbers.

    Notes
    -----
    The contacts are added once, in order of ``t_on``, to a union-find
    structure (union by size, path halving), as in Newman & Ziff, PRL 85,
    4104 (2000); counters of the spanning mass, of sum(s) and sum(s**2)
    over non-spanning clusters, of the spanning clusters and of the
    cluster sizes are updated at every merge.  Cost O(N + M α(N) + T·s_2)
    time for N wires, M contacts and T times (s_2, the second-largest
    cluster, bounds the reading of the size distribution) and O(N + T √N)
    memory, instead of O(T (N + M)) for rebuilding every snapshot.

    For a periodic boundary, spanning is not defined: ``spans``,
    ``spans_vertical`` and ``strength`` are NaN and ``mean_size`` runs over
    all clusters.

    Examples
    --------
    >>> import condperc as cp
    >>> h = cp.percolation.random_bond_history(8, 9, rng=1)
    >>> st = cp.percolation.history_stats(h, [0.0, 0.5, 1.0])
    >>> st.n_clusters[[0, 2]].tolist(), st.p_contact[[0, 2]].tolist()
    ([72, 1], [0.0, 1.0])

    See Also
    --------
    cluster_stats : The same statistics at one time, from an edge list.
    condperc.run_experiment : Takes them at every snapshot of every run.
    """
    history = check_history(history)
    t = history.times if times is None else check_times(times)
    rows, cols = history.rows, history.cols
    periodic = history.boundary == "periodic"
    c = history.contacts

    order = np.argsort(t, kind="stable")
    stops = np.searchsorted(c.t_on, t[order], side="right").astype(np.int64)
    counters, ptr, table = sweep(rows, cols, c.i, c.j, stops, periodic)
    # Back from sorted to requested order.
    inv = np.empty_like(order)
    inv[order] = np.arange(order.size)
    counters = counters[inv]
    lengths = np.diff(ptr)[inv]
    starts = ptr[:-1][inv]
    new_ptr = np.zeros(t.size + 1, np.int64)
    np.cumsum(lengths, out=new_ptr[1:])
    pick = np.concatenate(
        [np.arange(s, s + n, dtype=np.int64) for s, n in zip(starts, lengths, strict=True)]
        or [np.empty(0, np.int64)]
    )
    n = rows * cols
    n_bonds = n_lattice_bonds(rows, cols, periodic)
    sum_s = counters[:, 5]
    mean_size = np.where(sum_s > 0, counters[:, 6] / np.maximum(sum_s, 1), 0.0)
    nan = np.full(t.size, np.nan)
    return HistoryStats(
        times=_readonly(t.copy()),
        rows=rows,
        cols=cols,
        boundary=history.boundary,
        spans=_readonly(nan if periodic else counters[:, 3] > 0),
        spans_vertical=_readonly(nan.copy() if periodic else counters[:, 4] > 0),
        largest=_readonly(counters[:, 1]),
        n_clusters=_readonly(counters[:, 0]),
        mean_size=_readonly(mean_size),
        strength=_readonly(nan.copy() if periodic else counters[:, 2] / n),
        p_contact=_readonly(counters[:, 7] / n_bonds if n_bonds else nan.copy()),
        n_contacts=_readonly(stops[inv]),
        size_ptr=_readonly(new_ptr),
        size_table=_readonly(table[pick]),
    )
