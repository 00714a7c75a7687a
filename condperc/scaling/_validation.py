"""Input validation shared by the fits."""

from __future__ import annotations

import numpy as np

from .._errors import CondpercError, IllPosedFitError

__all__ = ["check_curve", "check_sigma"]


def check_curve(x, y, x_name: str, y_name: str) -> tuple[np.ndarray, np.ndarray]:
    """Two 1-D float arrays of equal length, finite, sorted by ``x``."""
    arrays = []
    for name, v in ((x_name, x), (y_name, y)):
        try:
            a = np.asarray(v, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise CondpercError(f"{name}: not an array of numbers ({exc})") from None
        if a.ndim != 1:
            raise CondpercError(f"{name}: must be one-dimensional, got shape {a.shape}")
        bad = ~np.isfinite(a)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise CondpercError(f"{name}: element {k} is not finite ({a[k]})")
        arrays.append(a)
    x, y = arrays
    if x.size != y.size:
        raise CondpercError(
            f"{y_name}: must have the same length as {x_name} ({x.size}), got {y.size}"
        )
    if x.size == 0:
        raise IllPosedFitError(f"{x_name}: no points to fit")
    order = np.argsort(x, kind="stable")
    return x[order], y[order]


def check_sigma(sigma, x, x_raw, name: str = "sigma") -> np.ndarray | None:
    """Positive finite standard errors, reordered like the sorted ``x``."""
    if sigma is None:
        return None
    s = np.asarray(sigma, dtype=np.float64)
    if s.ndim == 0:
        s = np.full(np.size(x_raw), float(s))
    if s.shape != np.shape(x_raw):
        raise CondpercError(f"{name}: must have the same length as the data, got {s.shape}")
    if not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise CondpercError(f"{name}: must be positive and finite")
    order = np.argsort(np.asarray(x_raw, dtype=np.float64), kind="stable")
    return s[order]
