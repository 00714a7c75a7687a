"""Contact histories: the plain data that the mechanics, the percolation
analysis and the circuits exchange.

A contact history is a list of wire pairs ``(i, j)`` with the etch time
``t_on`` at which each contact formed.  Wire ``(row, col)`` has node index
``row * cols + col``.  A contact is present at etch time ``t`` when
``t_on <= t`` (contacts are permanent).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from ._errors import CondpercError

__all__ = ["ContactHistory", "Contacts"]

_BOUNDARIES = ("rigid", "free", "periodic")


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Contacts:
    """Contacts between wires, sorted by the etch time at which they formed.

    Attributes
    ----------
    i, j : ndarray of int64, shape (M,)
        Node indices of the two wires, with ``i < j``.
    t_on : ndarray of float64, shape (M,)
        Etch time at which the contact formed, non-decreasing.

    Raises
    ------
    CondpercError
        If ``i``, ``j`` and ``t_on`` differ in length or a time is not finite.

    See Also
    --------
    ContactHistory : The contacts of an array over an etch.

    Examples
    --------
    >>> import condperc as cp
    >>> c = cp.Contacts([3, 0], [1, 1], [0.5, 0.2])   # sorted by time, i < j
    >>> c.i.tolist(), c.j.tolist(), c.count_at(0.3)
    ([0, 1], [1, 3], 1)
    """

    i: np.ndarray
    j: np.ndarray
    t_on: np.ndarray

    def __repr__(self) -> str:
        """One line: the number of contacts and the span of their formation times."""
        if not len(self):
            return "Contacts(0 contacts)"
        return f"Contacts({len(self)} contacts, t_on = {self.t_on[0]:g}..{self.t_on[-1]:g})"

    def __post_init__(self):
        i = np.asarray(self.i, dtype=np.int64).ravel()
        j = np.asarray(self.j, dtype=np.int64).ravel()
        t_on = np.asarray(self.t_on, dtype=np.float64).ravel()
        if not (i.shape == j.shape == t_on.shape):
            raise CondpercError(
                f"contacts: i, j and t_on must have the same length, got "
                f"{i.size}, {j.size}, {t_on.size}"
            )
        if not np.all(np.isfinite(t_on)):
            raise CondpercError("contacts: t_on must be finite")
        lo, hi = np.minimum(i, j), np.maximum(i, j)
        order = np.lexsort((hi, lo, t_on))
        object.__setattr__(self, "i", _readonly(lo[order]))
        object.__setattr__(self, "j", _readonly(hi[order]))
        object.__setattr__(self, "t_on", _readonly(t_on[order]))

    def __len__(self) -> int:
        return int(self.i.size)

    @classmethod
    def empty(cls) -> Contacts:
        return cls(np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0))

    def count_at(self, t: float) -> int:
        """Number of contacts present at etch time ``t`` (``t_on <= t``)."""
        return int(np.searchsorted(self.t_on, t, side="right"))

    def edges(self, t: float | None = None) -> np.ndarray:
        """(M, 2) int64 array of the contacts present at ``t`` (all if None)."""
        m = len(self) if t is None else self.count_at(t)
        return np.column_stack((self.i[:m], self.j[:m]))


@dataclass(frozen=True)
class ContactHistory:
    """The contacts of a ``rows x cols`` array of wires over an etch.

    This is what every analysis in condperc consumes.  :class:`EtchRun`
    (from the mechanics) and the random bond-percolation histories used for
    validation are both contact histories.

    Attributes
    ----------
    rows, cols : int
        Array size; wire ``(r, c)`` is node ``r * cols + c``.
    contacts : Contacts
        The contacts, sorted by formation time.
    times : ndarray of float64
        Snapshot times (etch-time units) at which the history is reported.
    boundary : {"rigid", "free", "periodic"}
        Boundary condition of the array.  With ``"periodic"`` spanning and
        electrodes are not defined.

    Raises
    ------
    CondpercError
        For a bad size, boundary or contacts outside the array.

    See Also
    --------
    condperc.simulate_etch : Makes one from the mechanics.
    condperc.percolation.random_bond_history : Makes one of uncorrelated bonds.
    condperc.percolation.history_stats : Its statistics at every time.

    Examples
    --------
    >>> import condperc as cp
    >>> h = cp.ContactHistory(2, 2, cp.Contacts([0, 0], [1, 2], [1.0, 3.0]), times=[1.0, 3.0])
    >>> h
    ContactHistory(2x2, 2 contacts, t = 1..3, rigid)
    >>> h.edges(2.0).tolist()
    [[0, 1]]
    """

    rows: int
    cols: int
    contacts: Contacts = field(default_factory=Contacts.empty)
    times: np.ndarray = field(default_factory=lambda: np.empty(0))
    boundary: str = "rigid"

    def __post_init__(self):
        for name in ("rows", "cols"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise CondpercError(f"{name}: must be a positive integer, got {v!r}")
            object.__setattr__(self, name, int(v))
        if self.boundary not in _BOUNDARIES:
            raise CondpercError(
                f"boundary: must be one of {', '.join(_BOUNDARIES)}, got {self.boundary!r}"
            )
        if not isinstance(self.contacts, Contacts):
            raise CondpercError("contacts: must be a condperc Contacts record")
        c = self.contacts
        n = self.rows * self.cols
        if len(c) and (c.i.min() < 0 or c.j.max() >= n or np.any(c.i == c.j)):
            raise CondpercError(
                f"contacts: node indices must be distinct and in [0, {n - 1}]"
            )
        object.__setattr__(
            self, "times", _readonly(np.asarray(self.times, dtype=np.float64).ravel())
        )

    @property
    def n_wires(self) -> int:
        return self.rows * self.cols

    def __repr__(self) -> str:
        """One line: ``EtchRun(20x20, 412 contacts, t = 1..13, rigid, converged)``."""
        t = self.times
        span = f"t = {t[0]:g}..{t[-1]:g}" if t.size else "no snapshots"
        parts = [f"{self.rows}x{self.cols}", f"{len(self.contacts)} contacts", span,
                 self.boundary]
        converged = getattr(self, "converged", None)
        if converged is not None and np.size(converged):
            bad = int(np.size(converged) - np.count_nonzero(converged))
            parts.append("converged" if bad == 0 else f"NOT converged at {bad} times")
        return f"{type(self).__name__}({', '.join(parts)})"

    def edges(self, t: float | None = None) -> np.ndarray:
        """(M, 2) array of the contacts present at etch time ``t``."""
        return self.contacts.edges(t)

    def graph(self, t: float | None = None) -> nx.Graph:
        """A :class:`networkx.Graph` of every wire and the contacts present at ``t``.

        Each node carries ``row``, ``col`` and ``pos`` (its lattice site,
        in units of the pitch); each edge carries ``t_on``.
        """
        g = nx.Graph()
        for k in range(self.n_wires):
            r, c = divmod(k, self.cols)
            g.add_node(k, row=r, col=c, pos=(float(c), float(r)))
        m = len(self.contacts) if t is None else self.contacts.count_at(t)
        c = self.contacts
        g.add_edges_from(
            (int(a), int(b), {"t_on": float(tt)})
            for a, b, tt in zip(c.i[:m], c.j[:m], c.t_on[:m], strict=True)
        )
        return g
