"""Benchmark: cluster statistics of a whole contact history.

``history_stats`` (one Newman-Ziff union-find pass, numba) against what a
user would otherwise write: a networkx graph grown snapshot by snapshot
with ``networkx.connected_components`` and numpy bookkeeping for the same
statistics at each snapshot.  Both are checked to agree.

Run: ``python benchmarks/percolation.py [--size 1000] [--times 13] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import time

import networkx as nx
import numpy as np

from condperc.percolation import history_stats, random_bond_history


def networkx_stats(history, times):
    """The statistics of ``history_stats`` via networkx, per snapshot."""
    rows, cols = history.rows, history.cols
    n = rows * cols
    c = history.contacts
    g = nx.Graph()
    g.add_nodes_from(range(n))
    node = np.arange(n)
    first, last = node % cols == 0, node % cols == cols - 1
    n_bonds = rows * (cols - 1) + cols * (rows - 1)
    lattice = ((c.j - c.i == 1) & (c.i % cols != cols - 1)) | (c.j - c.i == cols)
    done = 0
    out = {k: [] for k in ("spans", "largest", "n_clusters", "mean_size", "strength", "p")}
    for t in times:
        m = c.count_at(t)
        g.add_edges_from(zip(c.i[done:m].tolist(), c.j[done:m].tolist(), strict=True))
        done = m
        labels = np.empty(n, np.int64)
        for k, comp in enumerate(nx.connected_components(g)):
            labels[np.fromiter(comp, np.int64, len(comp))] = k
        sizes = np.bincount(labels)
        span = np.zeros(sizes.size, bool)
        touch_r = np.zeros(sizes.size, bool)
        span[labels[first]] = True
        touch_r[labels[last]] = True
        span &= touch_r
        rest = sizes[~span]
        out["spans"].append(bool(span.any()))
        out["largest"].append(int(sizes.max()))
        out["n_clusters"].append(int(sizes.size))
        out["mean_size"].append((rest**2).sum() / rest.sum() if rest.sum() else 0.0)
        out["strength"].append(sizes[span].sum() / n)
        # unique pairs: the random bond history has no duplicates
        out["p"].append(int(lattice[:m].sum()) / n_bonds)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=1000, help="L of the L x L array")
    ap.add_argument("--times", type=int, default=13, help="number of snapshot times")
    ap.add_argument("--repeat", type=int, default=3, help="repeats of history_stats (best)")
    args = ap.parse_args(argv)
    L = args.size
    times = np.arange(1, args.times + 1) / args.times  # like the paper's t = 1..13
    t0 = time.perf_counter()
    h = random_bond_history(L, L, rng=12345, times=times)
    t_gen = time.perf_counter() - t0
    t0 = time.perf_counter()
    history_stats(random_bond_history(8, 8, rng=0))  # load or compile the numba kernel
    t_warm = time.perf_counter() - t0
    best = np.inf
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        st = history_stats(h)
        best = min(best, time.perf_counter() - t0)
    t0 = time.perf_counter()
    ref = networkx_stats(h, times)
    t_nx = time.perf_counter() - t0
    # The two must agree exactly.
    assert st.spans.tolist() == ref["spans"]
    assert st.largest.tolist() == ref["largest"]
    assert st.n_clusters.tolist() == ref["n_clusters"]
    assert st.mean_size.tolist() == ref["mean_size"]
    assert st.strength.tolist() == ref["strength"]
    assert st.p_contact.tolist() == ref["p"]
    print(f"array {L} x {L}, {len(h.contacts):,} contact events, {times.size} times")
    print(f"  building the random history          {t_gen:8.3f} s (not timed below)")
    print(f"  numba kernel load/compile (first use) {t_warm:8.3f} s")
    print(f"  history_stats (best of {args.repeat})           {best:8.3f} s")
    print(f"  networkx.connected_components        {t_nx:8.3f} s (graph grown incrementally)")
    print(f"  speed-up                              {t_nx / best:8.1f} x  (results identical)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
