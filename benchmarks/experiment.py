"""Benchmarks of the experiment engine: time per run and its split, and scale-out.

    python benchmarks/experiment.py                 # 20x20 split + 8-point sweep on Dask
    python benchmarks/experiment.py --runs 40 --sweep-runs 100 --sweep-size 10

Prints, from one run of the script:

* the mean time per 20 x 20 run of the paper preset (``--size``), split
  into mechanics, statistics and circuits (the experiment's own timers);
* a sweep of 8 parameter points on a Dask ``LocalCluster`` with 2 workers
  against the same cluster with 1 worker, and their ratio (the speed-up).
"""

from __future__ import annotations

import argparse
import importlib
import tempfile
import time

import condperc as cp


def split(runs: int, size: int = 20) -> None:
    params = cp.preset("paper", rows=size, cols=size)
    t0 = time.perf_counter()
    res = cp.run_experiment(params, runs=runs, rng=1, progress=False)
    wall = time.perf_counter() - t0
    t = res.timings
    total = sum(t.values())
    print(f"{size}x{size} paper preset, {runs} runs serial: {wall:.1f} s wall, "
          f"{wall / runs:.2f} s per run")
    for key, value in t.items():
        print(f"  {key:11s} {value * 1e3:9.1f} ms per run ({100 * value / total:5.1f} %)")


def sweep(points: int, runs: int, size: int) -> None:
    from dask.distributed import Client, LocalCluster

    base = cp.preset("paper", rows=size, cols=size)
    spreads = [f"{0.05 + 0.2 * k / (points - 1):.3f}" for k in range(points)]
    times = {}
    # one cluster, scaled from 1 to 2 workers; each worker has imported condperc
    # before the clock starts, so the ratio is the sweep's, not the start-up's
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        for workers in (1, 2):
            cluster.scale(workers)
            client.wait_for_workers(workers)
            client.run(importlib.import_module, "condperc")
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                cp.experiment.run_sweep(base, {"length_spread": spreads}, runs=runs, rng=1,
                                        out=tmp, client=client, progress=False)
                times[workers] = time.perf_counter() - t0
    print(f"sweep: {points} points x {runs} runs of {size}x{size} on a Dask LocalCluster "
          f"(workers started and condperc imported before timing)")
    print(f"  1 worker  {times[1]:7.1f} s")
    print(f"  2 workers {times[2]:7.1f} s   speed-up {times[1] / times[2]:.2f}x")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--size", type=int, default=20, help="array size of the split (20)")
    ap.add_argument("--points", type=int, default=8)
    ap.add_argument("--sweep-runs", type=int, default=100)
    ap.add_argument("--sweep-size", type=int, default=10)
    args = ap.parse_args(argv)
    split(args.runs, args.size)
    sweep(args.points, args.sweep_runs, args.sweep_size)


if __name__ == "__main__":
    main()
