"""Percolation analysis of contact histories.

Cluster statistics of one contact graph
    :func:`cluster_stats` returning :class:`ClusterStats` (spanning,
    largest cluster, number of clusters, mean size S, strength P∞, fraction
    p of lattice bonds in contact).
Over a whole contact history, in one incremental pass
    :func:`history_stats` returning :class:`HistoryStats` (the same
    statistics as arrays over time, and the cluster-size distribution).
Validation problems with exact answers
    :func:`random_bond_history` (uncorrelated bond percolation as a contact
    history), :func:`lattice_bonds`, and :func:`validate_bond_percolation`
    (p_c, ν, β/ν, γ/ν and the crossing probability on L x (L+1) arrays,
    beside the exact 2D values).
"""

from ._exact import BondPercolationValidation, validate_bond_percolation
from ._history import HistoryStats, history_stats
from ._random import lattice_bonds, random_bond_history
from ._stats import ClusterStats, cluster_stats

__all__ = [
    "BondPercolationValidation",
    "ClusterStats",
    "HistoryStats",
    "cluster_stats",
    "history_stats",
    "lattice_bonds",
    "random_bond_history",
    "validate_bond_percolation",
]
