"""Benchmark of the etch simulation (condperc.simulate_etch), paper preset.

For each array size: wall time of a full etch (t = 0..13, dt = 0.05, 260
steps), relaxation iterations per etch step, and time per wire per step.
Side by side, from the same run of this script: the same etch with every
linear solve done by sparse LU (SuperLU, the textbook Newton a user would
write first) instead of preconditioned CG, as a ratio.

Usage::

    python benchmarks/mechanics.py                 # 20x20, 50x50, 100x100
    python benchmarks/mechanics.py --big           # also 300x300 (slow)
    python benchmarks/mechanics.py --sizes 20 --seeds 3
"""

from __future__ import annotations

import argparse
import time

import condperc as cp
from condperc.mechanics import _relax


def _one(size: int, seed: int, direct: bool = False):
    params = cp.preset("paper", rows=size, cols=size)
    saved = _relax.DIRECT_MAX
    _relax.DIRECT_MAX = 10**9 if direct else saved
    try:
        t0 = time.perf_counter()
        run = cp.simulate_etch(params, rng=seed)
        wall = time.perf_counter() - t0
    finally:
        _relax.DIRECT_MAX = saved
    steps = round(params.t_max / params.dt)
    return wall, steps, int(run.iterations.sum()), len(run.contacts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[20, 50, 100])
    ap.add_argument("--big", action="store_true", help="add 300x300")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--compare-up-to", type=int, default=50,
                    help="largest size also run with sparse LU for the ratio")
    args = ap.parse_args(argv)
    sizes = args.sizes + ([300] if args.big else [])
    cp.simulate_etch(cp.preset("paper", rows=4, cols=4, t_max=6), rng=0)  # numba warm-up
    print(f"{'size':>8} {'seed':>4} {'wall s':>8} {'iter/step':>9} {'us/wire/step':>12} "
          f"{'contacts':>8} {'LU wall s':>9} {'LU/CG':>6}")
    for size in sizes:
        for seed in range(args.seeds):
            wall, steps, iters, ncont = _one(size, seed)
            per = wall / (size * size * steps) * 1e6
            lu = ""
            if size <= args.compare_up_to:
                lu_wall = _one(size, seed, direct=True)[0]
                lu = f"{lu_wall:9.2f} {lu_wall / wall:6.2f}"
            print(f"{size:>4}x{size:<3} {seed:>4} {wall:8.2f} {iters / steps:9.1f} "
                  f"{per:12.2f} {ncont:8d} {lu}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
