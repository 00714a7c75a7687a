"""Brute-force geometry of a simulated etch, the independent check of its snapshots."""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import pdist, squareform


def all_gaps(run, t: float) -> np.ndarray:
    """Square matrix of tip-tip gaps (m) at snapshot ``t``, minimum image if periodic."""
    x = run.tip_positions(t)
    p = run.params
    if run.boundary == "periodic":
        box = np.array([p.cols, p.rows]) * p.pitch
        d = x[:, None, :] - x[None, :, :]
        d -= box * np.rint(d / box)
        dist = np.sqrt((d**2).sum(-1))
    else:
        dist = squareform(pdist(x))
    gaps = dist - 2 * p.radius
    np.fill_diagonal(gaps, np.inf)
    return gaps
