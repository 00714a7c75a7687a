"""Lattice bonds and random bond histories on a scaled time axis (tests, benchmarks).

The histories are :func:`condperc.percolation.random_bond_history` with the
formation times stretched to ``[0, t_scale)``, so that etch times 1..13 of
the paper's axis can be used.
"""

from __future__ import annotations

from .._history import ContactHistory, Contacts
from ..percolation._random import lattice_bonds, random_bond_history

__all__ = ["lattice_bonds", "uniform_bond_history"]


def uniform_bond_history(rows: int, cols: int, *, rng=None, t_scale: float = 1.0,
                         boundary: str = "rigid") -> ContactHistory:
    """:func:`condperc.percolation.random_bond_history` on the time axis ``[0, t_scale)``.

    At time ``t_scale * p`` the contacts present are bond percolation at
    occupation probability ``p``.
    """
    h = random_bond_history(rows, cols, rng=rng, boundary=boundary)
    if t_scale == 1.0:
        return h
    c = h.contacts
    return ContactHistory(rows, cols, Contacts(c.i, c.j, c.t_on * t_scale),
                          times=h.times * t_scale, boundary=h.boundary)
