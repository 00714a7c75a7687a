"""Random bond-percolation histories, the validation problem with exact answers."""

from __future__ import annotations

import numpy as np

from .._deprecation import warn_deprecated
from .._errors import CondpercError
from .._history import ContactHistory, Contacts
from ._validation import check_boundary, check_shape, check_times

__all__ = ["lattice_bonds", "n_lattice_bonds", "random_bond_history"]


def n_lattice_bonds(rows: int, cols: int, periodic: bool) -> int:
    """Number of distinct nearest-neighbour pairs of a ``rows x cols`` lattice."""
    if not periodic:
        return rows * (cols - 1) + cols * (rows - 1)

    def ring(n):  # distinct neighbour pairs on a ring of n sites
        return 0 if n == 1 else (1 if n == 2 else n)

    return rows * ring(cols) + cols * ring(rows)


def lattice_bonds(rows: int, cols: int, *, boundary: str = "rigid",
                  periodic: bool | None = None) -> np.ndarray:
    """The nearest-neighbour pairs of a ``rows x cols`` square lattice.

    Parameters
    ----------
    rows, cols : int
        Lattice size; site ``(r, c)`` is ``r*cols + c``.
    boundary : {"rigid", "free", "periodic"}, optional
        ``"periodic"`` adds the wrap-around pairs (each distinct pair
        once); ``"rigid"`` and ``"free"`` give the same lattice.
    periodic : bool, optional
        Deprecated: ``periodic=True`` is ``boundary="periodic"``.

    Returns
    -------
    ndarray of int64, shape (B, 2)
        Pairs ``(a, b)`` with ``a < b``: the horizontal bonds row by row,
        then the vertical bonds; ``B = rows*(cols-1) + cols*(rows-1)`` when
        not periodic.

    Raises
    ------
    CondpercError
        If ``rows``, ``cols`` or ``boundary`` is invalid.

    See Also
    --------
    random_bond_history : These bonds, each with a random formation time.
    cluster_stats : Statistics of a subset of them.

    Examples
    --------
    >>> import condperc as cp
    >>> cp.percolation.lattice_bonds(2, 3)
    array([[0, 1],
           [1, 2],
           [3, 4],
           [4, 5],
           [0, 3],
           [1, 4],
           [2, 5]])
    >>> len(cp.percolation.lattice_bonds(3, 4, boundary="periodic"))
    24
    """
    if periodic is not None:
        warn_deprecated("lattice_bonds(periodic=...)", "lattice_bonds(boundary='periodic')")
        boundary = "periodic" if periodic else "rigid"
    periodic = check_boundary(boundary) == "periodic"
    rows, cols = check_shape(rows, cols)
    site = np.arange(rows * cols, dtype=np.int64).reshape(rows, cols)
    pairs = [
        np.column_stack((site[:, :-1].ravel(), site[:, 1:].ravel())),
        np.column_stack((site[:-1, :].ravel(), site[1:, :].ravel())),
    ]
    if periodic and cols > 2:
        pairs.insert(1, np.column_stack((site[:, 0], site[:, -1])))
    if periodic and rows > 2:
        pairs.append(np.column_stack((site[0, :], site[-1, :])))
    return np.sort(np.concatenate(pairs), axis=1)


def random_bond_history(
    rows: int,
    cols: int,
    *,
    rng=None,
    times=None,
    boundary: str = "rigid",
) -> ContactHistory:
    """A contact history whose snapshot at time p is bond percolation at p.

    Every nearest-neighbour bond of the lattice gets an independent time
    ``t_on ~ Uniform[0, 1)``, so the contacts present at ``t = p`` are an
    independent random subset of the bonds in which each bond is present
    with probability ``p``.  The history can be used wherever an
    :class:`~condperc.EtchRun` is (it is the uncorrelated control case of
    the etch).

    Parameters
    ----------
    rows, cols : int
        Array size.
    rng : None, int, numpy.random.SeedSequence or numpy.random.Generator, optional
        Source of randomness (keyword only).
    times : array_like of float, optional
        Snapshot times stored in the history; default 101 points from 0 to 1.
    boundary : {"rigid", "free", "periodic"}, optional
        ``"periodic"`` includes the wrap-around bonds; ``"rigid"`` (the
        default, as everywhere) and ``"free"`` give the same lattice and
        differ only in the label the history carries.

    Returns
    -------
    ContactHistory
        Its contacts are the lattice bonds, in order of formation.

    Raises
    ------
    CondpercError
        If ``rows``, ``cols``, ``rng``, ``times`` or ``boundary`` is invalid.

    Notes
    -----
    O(B log B) for B bonds (the sort by time).

    Examples
    --------
    >>> import condperc as cp
    >>> h = cp.percolation.random_bond_history(4, 5, rng=0)
    >>> len(h.contacts), h.contacts.count_at(1.0)   # 4*4 + 5*3 bonds
    (31, 31)

    See Also
    --------
    lattice_bonds : The bonds.
    validate_bond_percolation : The exact answers these histories must give.
    """
    rows, cols = check_shape(rows, cols)
    boundary = check_boundary(boundary)
    try:
        rng = np.random.default_rng(rng)
    except (TypeError, ValueError) as exc:
        raise CondpercError(f"rng: not a seed or Generator ({exc})") from None
    t = np.linspace(0.0, 1.0, 101) if times is None else check_times(times)
    bonds = lattice_bonds(rows, cols, boundary=boundary)
    t_on = rng.random(len(bonds))
    order = np.argsort(t_on, kind="stable")
    contacts = Contacts(bonds[order, 0], bonds[order, 1], t_on[order])
    return ContactHistory(rows, cols, contacts, times=t, boundary=boundary)
