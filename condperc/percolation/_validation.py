"""Input validation shared by the public percolation functions.

Every check raises :class:`~condperc.CondpercError` with a one-line message
that names the offending argument (and row or element, where there is one).
"""

from __future__ import annotations

import numbers

import numpy as np

from .._errors import CondpercError
from .._history import ContactHistory

__all__ = ["check_boundary", "check_edges", "check_history", "check_shape", "check_times"]

_BOUNDARIES = ("rigid", "free", "periodic")


def check_shape(rows, cols) -> tuple[int, int]:
    """Return ``(rows, cols)`` as positive Python ints."""
    out = []
    for name, v in (("rows", rows), ("cols", cols)):
        if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 1:
            raise CondpercError(f"{name}: must be a positive integer, got {v!r}")
        out.append(int(v))
    return out[0], out[1]


def check_boundary(boundary) -> str:
    if boundary not in _BOUNDARIES:
        raise CondpercError(f"boundary: must be one of {', '.join(_BOUNDARIES)}, got {boundary!r}")
    return boundary


def check_edges(edges, n_wires: int) -> np.ndarray:
    """Return ``edges`` as a C-contiguous (M, 2) int64 array of valid wire indices.

    Integer arrays and float arrays holding whole numbers are accepted; an
    empty sequence is an empty graph.  NaN, non-integral values, indices
    outside ``[0, n_wires)`` and self contacts are refused.
    """
    try:
        a = np.asarray(edges)
    except (TypeError, ValueError) as exc:
        raise CondpercError(f"edges: not an array of wire pairs ({exc})") from None
    if a.size == 0:
        return np.empty((0, 2), np.int64)
    if a.ndim != 2 or a.shape[1] != 2:
        raise CondpercError(f"edges: must have shape (M, 2), got {a.shape}")
    if a.dtype == np.bool_ or not (
        np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)
    ):
        raise CondpercError(f"edges: must hold integer wire indices, got dtype {a.dtype}")
    if np.issubdtype(a.dtype, np.floating):
        bad = ~np.isfinite(a)
        if bad.any():
            row = int(np.argwhere(bad)[0, 0])
            raise CondpercError(f"edges: row {row} contains NaN or infinity: {a[row].tolist()}")
        frac = a != np.round(a)
        if frac.any():
            row = int(np.argwhere(frac)[0, 0])
            raise CondpercError(f"edges: row {row} is not a pair of integers: {a[row].tolist()}")
    out_of_range = (a < 0) | (a >= n_wires)
    if out_of_range.any():
        row = int(np.argwhere(out_of_range)[0, 0])
        raise CondpercError(
            f"edges: row {row} has a wire index outside [0, {n_wires - 1}]: "
            f"{np.asarray(a[row]).tolist()}"
        )
    a = np.ascontiguousarray(a, dtype=np.int64)
    loops = a[:, 0] == a[:, 1]
    if loops.any():
        row = int(np.flatnonzero(loops)[0])
        raise CondpercError(f"edges: row {row} joins wire {a[row, 0]} to itself")
    return a


def check_times(times) -> np.ndarray:
    """Return ``times`` as a 1-D float64 array of finite values."""
    try:
        t = np.asarray(times, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise CondpercError(f"times: not an array of numbers ({exc})") from None
    if t.ndim > 1:
        raise CondpercError(f"times: must be one-dimensional, got shape {t.shape}")
    t = np.atleast_1d(t)
    bad = ~np.isfinite(t)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise CondpercError(f"times: element {k} is not finite ({t[k]})")
    return t


def check_history(history) -> ContactHistory:
    if not isinstance(history, ContactHistory):
        raise CondpercError(
            f"history: must be a condperc ContactHistory (or EtchRun), got {type(history).__name__}"
        )
    return history
