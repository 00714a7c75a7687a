"""Benchmark of the etch simulation (condperc.simulate_etch), paper preset.

For each array size: wall time of a full etch (t = 0..13, dt = 0.05, 260
steps), relaxation iterations per etch step, and time per wire per step.
Side by side, from the same run of this script, as ratios: the same etch
with every linear solve done by sparse LU (SuperLU, the textbook Newton a
user would write first) instead of preconditioned CG; and, for arrays of
4096 wires or more, the same etch with every snap region iterated as a view
of the whole array with O(N) bookkeeping (label scans, one pass over every
pair), the method of small arrays, instead of a model cut out of the region.
With ``--timed R``, also the cost of timing each snap within its etch step
(``contact_time_resolution = R``) against contacts timed at the steps.
These columns time the welded model (rigid bundles), whose solver options
they compare; the last two columns time the default sliding model on the
same lengths (arrays up to ``--sliding-up-to``), as a ratio to welded.

Usage::

    python benchmarks/mechanics.py                 # 20x20, 50x50, 100x100
    python benchmarks/mechanics.py --big           # also 300x300 (slow)
    python benchmarks/mechanics.py --sizes 20 --seeds 3
    python benchmarks/mechanics.py --sizes 100 200 --compare-up-to 0
    python benchmarks/mechanics.py --report paper --sizes 20 --seeds 4
    python benchmarks/mechanics.py --sizes 20 --seeds 5 --timed 1e-3

``--report`` prints, instead of timings, how the clumping proceeds: first
contact time, contact fraction p(t), bundle-size distribution, largest
cluster and left-right spanning at every integer etch time.
"""

from __future__ import annotations

import argparse
import time

import networkx as nx
import numpy as np

import condperc as cp
from condperc.mechanics import MechanicsOptions

_BINS = ((1, 1), (2, 2), (3, 3), (4, 4), (5, 8), (9, 16), (17, 64), (65, 10**9))


def _report(preset: str, size: int, seed: int, zipping: bool = True) -> None:
    params = cp.preset(preset, rows=size, cols=size, zipping=zipping, contact_model="welded")
    t0 = time.perf_counter()
    run = cp.simulate_etch(params, rng=seed)
    wall = time.perf_counter() - t0
    bonds = 2 * size * (size - 1)
    first = run.contacts.t_on[0] if len(run.contacts) else float("nan")
    print(f"\n{preset} {size}x{size} seed {seed} zipping {zipping}: {wall:.1f} s, "
          f"first contact at t = "
          f"{first:g}")
    head = " ".join(f"{a}-{b}" if a != b else f"{a}" for a, b in _BINS).replace("65-1000000000",
                                                                              ">64")
    print(f"{'t':>4} {'p':>6} {'largest':>7} {'spans':>5}  clusters by size [{head}]")
    for t in run.times:
        g = run.graph(t)
        comps = list(nx.connected_components(g))
        sizes = np.array([len(c) for c in comps])
        hist = [int(((sizes >= a) & (sizes <= b)).sum()) for a, b in _BINS]
        spans = any(any(k % size == 0 for k in c) and any(k % size == size - 1 for k in c)
                    for c in comps if len(c) > 1)
        p = run.contacts.count_at(t) / bonds
        print(f"{t:4g} {p:6.3f} {sizes.max():7d} {spans!s:>5}  {hist}")


#: The solver options of each alternative method (see :func:`_one`).
_MODES = {
    "default": MechanicsOptions(),
    "lu": MechanicsOptions(welded_direct_max=10**9, welded_dense_max=0),
    "views": MechanicsOptions(extract_min=10**12, member_lists_min=10**12,
                              adjacency_min=10**12),
}


def _one(size: int, seed: int, mode: str = "default", resolution: float = 0.0,
         model: str = "welded"):
    """Wall time, steps, iterations and contacts of one etch.

    ``mode``: "lu" solves everything by SuperLU; "views" relaxes every snap
    region as a view of the whole array with O(N) bookkeeping.
    ``resolution``: contact_time_resolution (each snap timed within its step).
    ``model``: the contact model.
    """
    params = cp.preset("paper", rows=size, cols=size, contact_time_resolution=resolution,
                       contact_model=model)
    t0 = time.perf_counter()
    run = cp.simulate_etch(params, rng=seed, options=_MODES[mode])
    wall = time.perf_counter() - t0
    steps = round(params.t_max / params.dt)
    return wall, steps, int(run.iterations.sum()), len(run.contacts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[20, 50, 100])
    ap.add_argument("--big", action="store_true", help="add 300x300")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--compare-up-to", type=int, default=50,
                    help="largest size also run with sparse LU for the ratio")
    ap.add_argument("--compare-views-up-to", type=int, default=200,
                    help="largest size also run with whole-array views for the ratio")
    ap.add_argument("--timed", type=float, default=0.0, metavar="R",
                    help="also run each size with contact_time_resolution = R (ratio to dt)")
    ap.add_argument("--sliding-up-to", type=int, default=20,
                    help="largest size also run with sliding contacts for the ratio")
    ap.add_argument("--report", choices=sorted(cp.PRESETS), help="clumping report instead")
    ap.add_argument("--no-zipping", action="store_true", help="rigid bundles (report only)")
    args = ap.parse_args(argv)
    sizes = args.sizes + ([300] if args.big else [])
    if args.report:
        for size in sizes:
            for seed in range(args.seeds):
                _report(args.report, size, seed, zipping=not args.no_zipping)
        return 0
    cp.simulate_etch(cp.preset("paper", rows=4, cols=4, t_max=6), rng=0)  # numba warm-up
    print(f"{'size':>8} {'seed':>4} {'wall s':>8} {'iter/step':>9} {'us/wire/step':>12} "
          f"{'contacts':>8} {'LU wall s':>9} {'LU/CG':>6} {'views s':>8} {'views/parts':>11}"
          + (f" {'timed s':>8} {'timed/dt':>8}" if args.timed else "")
          + f" {'sliding s':>9} {'sliding/welded':>14}")
    for size in sizes:
        for seed in range(args.seeds):
            wall, steps, iters, ncont = _one(size, seed)
            per = wall / (size * size * steps) * 1e6
            lu = f"{'':>9} {'':>6}"
            if size <= args.compare_up_to:
                lu_wall = _one(size, seed, "lu")[0]
                lu = f"{lu_wall:9.2f} {lu_wall / wall:6.2f}"
            views = ""
            if (MechanicsOptions().extract_min <= size * size
                    and size <= args.compare_views_up_to):
                views_wall = _one(size, seed, "views")[0]
                views = f" {views_wall:8.2f} {views_wall / wall:11.2f}"
            if args.timed:
                if not views:
                    views = f" {'':>8} {'':>11}"
                timed_wall = _one(size, seed, resolution=args.timed)[0]
                views += f" {timed_wall:8.2f} {timed_wall / wall:8.2f}"
            sliding = ""
            if size <= args.sliding_up_to:
                sliding_wall = _one(size, seed, model="sliding")[0]
                sliding = f" {sliding_wall:9.2f} {sliding_wall / wall:14.2f}"
            print(f"{size:>4}x{size:<3} {seed:>4} {wall:8.2f} {iters / steps:9.1f} "
                  f"{per:12.2f} {ncont:8d} {lu}{views}{sliding}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
