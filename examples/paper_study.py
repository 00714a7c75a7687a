"""The source paper's numerical study, reproduced beside the exact values.

    python examples/paper_study.py --runs 500 --sizes 16,32,64

is the full study (the paper used 500 runs); smaller numbers give a quick
look.  The report is written to ``paper/report.md`` and ``report.html``.
"""

from __future__ import annotations

import argparse

from condperc.study import run_paper_study


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--size", type=int, default=20, help="main ensembles' array size")
    ap.add_argument("--sizes", default="12,16,24")
    ap.add_argument("--fss-runs", type=int, default=None)
    ap.add_argument("--fss-t-max", type=float, default=30.0,
                    help="last etch time of the finite-size-scaling ensembles")
    ap.add_argument("--bootstrap", type=int, default=200,
                    help="bootstrap resamples for the errors of the data collapse")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="paper")
    args = ap.parse_args(argv)
    sizes = tuple(int(s) for s in args.sizes.split(",") if s)
    study = run_paper_study(runs=args.runs, size=args.size, sizes=sizes,
                            fss_runs=args.fss_runs, fss_t_max=args.fss_t_max,
                            n_bootstrap=args.bootstrap,
                            out=args.out, workers=args.workers, progress=True)
    print((study.out / "report.md").read_text(encoding="utf-8"))


if __name__ == "__main__":
    main()
