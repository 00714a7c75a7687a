"""The virtual etch-conductance experiment, from Python.

Etch an ensemble of nanowire arrays, watch them clump, and read the current
that the paper's proposed experiment would measure across the array.

    python examples/virtual_etch_experiment.py --runs 40 --out etch-demo

The defaults (a 12 x 12 paper-preset array with a free boundary, etched to
t = 26) are chosen so that the array starts to conduct within the etch; the
paper's own setting (20 x 20, rigid boundary, t = 1..13) is `make run`.
"""

from __future__ import annotations

import argparse

import condperc as cp


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--size", type=int, default=12)
    ap.add_argument("--t-max", type=float, default=26.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="etch-demo")
    args = ap.parse_args(argv)

    params = cp.preset("paper", rows=args.size, cols=args.size, boundary="free",
                       t_max=args.t_max)
    result = cp.run_experiment(params, runs=args.runs, rng=1, workers=args.workers,
                               out=args.out, progress=True, figures=True)
    s = result.summary
    conducting = s[s["conductance_mean_S"] > 0]
    print(s[["t", "p_span", "p_contact", "mean_size", "conductance_mean_S",
             "current_mean_A"]].to_string(index=False))
    if len(conducting):
        first = conducting.iloc[0]
        print(f"\nthe array first conducts at t = {first.t:g} "
              f"(P_span = {first.p_span:.2f}, I = {first.current_mean_A:.3g} A at "
              f"{params.bias_voltage:g} V)")
    else:
        print("\nno run conducted within the etch")
    print(f"figures in {result.out / 'figures'}")


if __name__ == "__main__":
    main()
