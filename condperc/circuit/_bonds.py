"""Random bond histories on the square lattice, for tests, benchmarks and validation.

A private stand-in for ``condperc.percolation.random_bond_history`` (which
is written in parallel): every nearest-neighbour bond of a ``rows x cols``
lattice gets an independent formation time ``t_on ~ Uniform(0, 1)``, so the
contacts present at time ``p`` are bond percolation at occupation ``p``.
"""

from __future__ import annotations

import numpy as np

from .._history import ContactHistory, Contacts

__all__ = ["lattice_bonds", "uniform_bond_history"]


def lattice_bonds(rows: int, cols: int) -> np.ndarray:
    """(M, 2) nearest-neighbour bonds of a ``rows x cols`` lattice, node ``r*cols + c``."""
    node = np.arange(rows * cols, dtype=np.int64).reshape(rows, cols)
    horizontal = np.column_stack((node[:, :-1].ravel(), node[:, 1:].ravel()))
    vertical = np.column_stack((node[:-1, :].ravel(), node[1:, :].ravel()))
    return np.vstack((horizontal, vertical))


def uniform_bond_history(rows: int, cols: int, *, rng=None, t_scale: float = 1.0,
                         boundary: str = "rigid") -> ContactHistory:
    """Every lattice bond, with formation time ``t_scale * Uniform(0, 1)``.

    At time ``t_scale * p`` the contacts present are bond percolation at
    occupation probability ``p``.
    """
    gen = np.random.default_rng(rng)
    bonds = lattice_bonds(rows, cols)
    t_on = t_scale * gen.random(bonds.shape[0])
    return ContactHistory(rows, cols, Contacts(bonds[:, 0], bonds[:, 1], t_on),
                          times=np.empty(0), boundary=boundary)
