"""Sheet conductance G_sheet(t) in S/sq for two presets, and its size dependence.

Ensembles of etches of L x L arrays (free boundary, physical junctions,
four-point sensing, so that no invented resistance enters) for each preset
and each size; prints the mean G_sheet at every snapshot time per size, the
finite-size summary at the last time, and draws one figure.  Run from the
repository root:

    python examples/sheet_conductance_fss.py [--sizes 8,12,16,24] [--runs 8]
        [--t-max 20] [--workers 1] [--figure FILE]

The README's figure and table (``docs/figures/sheet_fss.png``) come from
``--sizes 8,12,16,24 --runs 8,6,4,3``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import condperc as cp

PRESETS = ("paper", "gold")


def _ints(text: str) -> list[int]:
    return [int(x) for x in text.split(",") if x.strip()]


def ensemble(name: str, size: int, runs: int, t_max: float, workers: int, seed: int):
    """Mean and standard error of G_sheet (S/sq) at each snapshot time."""
    params = cp.preset(name, rows=size, cols=size, boundary="free", t_max=t_max,
                       junction="physical", electrodes="four_point")
    result = cp.run_experiment(params, runs=runs, rng=seed, workers=workers, progress=False,
                               figures=False)
    g = result.dataset["sheet_conductance_S_sq"].values
    err = g.std(axis=0, ddof=1) / np.sqrt(runs) if runs > 1 else np.full(g.shape[1], np.nan)
    return result.times, g.mean(axis=0), err, result.summary["p_span"].to_numpy()


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=_ints, default=[8, 12, 16, 24])
    parser.add_argument("--runs", type=_ints, default=[8, 6, 4, 3],
                        help="runs per size (one value for all, or one per size)")
    parser.add_argument("--t-max", type=float, default=20.0)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--rng", type=int, default=17)
    parser.add_argument("--figure", type=Path, default=None)
    args = parser.parse_args(argv)
    runs = args.runs * len(args.sizes) if len(args.runs) == 1 else args.runs
    if len(runs) != len(args.sizes):
        parser.error("--runs: give one value or one per size")
    found = {}
    for name in PRESETS:
        for size, n in zip(args.sizes, runs, strict=True):
            try:
                found[name, size] = ensemble(name, size, n, args.t_max, args.workers, args.rng)
            except cp.ConvergenceError as exc:
                # an etch whose relaxation fails is reported, not hidden; the size is left out
                print(f"{name}, L = {size}: left out ({exc})", flush=True)
                continue
            print(f"{name}, L = {size}: {n} runs done", flush=True)
    times = next(iter(found.values()))[0]
    sizes = {name: [s for s in args.sizes if (name, s) in found] for name in PRESETS}
    for name in PRESETS:
        print(f"{name}: mean G_sheet (S/sq), four-point, physical junctions, free boundary")
        print("    t " + "".join(f"{f'L = {s}':>13s}" for s in sizes[name]))
        for k, t in enumerate(times):
            print(f"{t:5g} " + "".join(f"{found[name, s][1][k]:13.4g}" for s in sizes[name]))
        print(f"  at t = {times[-1]:g}: " + ", ".join(
            f"L = {s}: {found[name, s][1][-1]:.4g} +- {found[name, s][2][-1]:.2g} "
            f"(P_span {found[name, s][3][-1]:.2f})" for s in sizes[name]))
    if args.figure is not None:
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, len(PRESETS), figsize=(10, 3.8), sharey=False)
        for ax, name in zip(np.atleast_1d(axes), PRESETS, strict=True):
            for s in sizes[name]:
                t, mean, err, _ = found[name, s]
                ax.errorbar(t, mean, yerr=np.nan_to_num(err), marker="o", ms=3, capsize=2,
                            label=f"L = {s}")
            ax.set_title(f"{name} preset, physical junctions")
            ax.set_xlabel("etch time t")
            ax.set_ylabel("G_sheet (S/sq), four-point")
            ax.legend(fontsize=8)
        fig.tight_layout()
        args.figure.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.figure, dpi=110)
        plt.close(fig)
        print(f"figure: {args.figure}")
    return found


if __name__ == "__main__":
    main()
