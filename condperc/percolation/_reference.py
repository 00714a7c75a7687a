"""Slow, obviously correct reference implementations, for the tests.

Each statistic is computed straight from its definition with networkx, with
no incremental bookkeeping, so that the fast kernels can be checked against
it.  Do not use these for real work: they cost O(N + M) Python operations
per snapshot.
"""

from __future__ import annotations

from collections import Counter

import networkx as nx

from ._stats import ClusterStats

__all__ = ["cluster_sizes_reference", "cluster_stats_reference", "lattice_pairs_reference"]


def lattice_pairs_reference(rows: int, cols: int, periodic: bool = False) -> set:
    """The set of nearest-neighbour pairs, as frozensets of two wire indices."""
    pairs = set()
    for r in range(rows):
        for c in range(cols):
            here = r * cols + c
            for dr, dc in ((0, 1), (1, 0)):
                rr, cc = r + dr, c + dc
                if periodic:
                    rr, cc = rr % rows, cc % cols
                elif rr >= rows or cc >= cols:
                    continue
                there = rr * cols + cc
                if there != here:
                    pairs.add(frozenset((here, there)))
    return pairs


def _components(edges, rows, cols):
    g = nx.Graph()
    g.add_nodes_from(range(rows * cols))
    g.add_edges_from((int(a), int(b)) for a, b in edges)
    return [set(c) for c in nx.connected_components(g)]


def cluster_stats_reference(edges, rows: int, cols: int, boundary: str = "rigid") -> ClusterStats:
    """:func:`condperc.cluster_stats`, from the definitions, with networkx."""
    periodic = boundary == "periodic"
    n = rows * cols
    comps = _components(edges, rows, cols)

    def touches(comp, side):
        return any(side(k // cols, k % cols) for k in comp)

    def h_span(comp):
        return touches(comp, lambda r, c: c == 0) and touches(comp, lambda r, c: c == cols - 1)

    def v_span(comp):
        return touches(comp, lambda r, c: r == 0) and touches(comp, lambda r, c: r == rows - 1)

    spanning = [] if periodic else [c for c in comps if h_span(c)]
    rest = [c for c in comps if not (not periodic and h_span(c))]
    sum_s = sum(len(c) for c in rest)
    sum_s2 = sum(len(c) ** 2 for c in rest)
    lattice = lattice_pairs_reference(rows, cols, periodic)
    touching = {frozenset((int(a), int(b))) for a, b in edges} & lattice
    nan = float("nan")
    return ClusterStats(
        spans=nan if periodic else bool(spanning),
        spans_vertical=nan if periodic else any(v_span(c) for c in comps),
        largest=max(len(c) for c in comps),
        n_clusters=len(comps),
        mean_size=sum_s2 / sum_s if sum_s else 0.0,
        strength=nan if periodic else sum(len(c) for c in spanning) / n,
        p_contact=len(touching) / len(lattice) if lattice else nan,
    )


def cluster_sizes_reference(edges, rows: int, cols: int) -> Counter:
    """Counter mapping cluster size to the number of clusters of that size."""
    return Counter(len(c) for c in _components(edges, rows, cols))
