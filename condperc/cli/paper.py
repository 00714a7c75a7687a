"""``condperc paper``: the source paper's numerical study, beside the exact values."""

from __future__ import annotations

import argparse
import contextlib
from pathlib import Path

from .._io import TEMPORARY_GLOB, FolderLock
from ..study import run_paper_study
from ._common import non_empty_path, non_negative_int, positive_int

HELP = "reproduce the paper's study (Figs. 4-8, exponents) and write a report"


def _sizes(text: str):
    try:
        sizes = tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected sizes like 16,32,64, got {text!r}") from None
    return sizes


def add_arguments(parser):
    parser.add_argument("--runs", type=positive_int, default=500,
                        help="runs per 20x20 ensemble (the paper: 500)")
    parser.add_argument("--size", type=positive_int, default=20,
                        help="linear size of the main ensembles (20)")
    parser.add_argument("--sizes", type=_sizes, default=(16, 32, 64),
                        help="array sizes of the finite-size-scaling part (16,32,64)")
    parser.add_argument("--fss-runs", type=positive_int, default=None,
                        help="runs per finite-size-scaling size")
    parser.add_argument("--fss-boundary", choices=("rigid", "free"), default="free",
                        help="boundary of the finite-size-scaling ensembles (free)")
    parser.add_argument("--fss-t-max", type=float, default=30.0,
                        help="last etch time of the finite-size-scaling ensembles (30)")
    parser.add_argument("--bootstrap", type=positive_int, default=200, metavar="B",
                        help="bootstrap resamples for the errors of the data collapse (200)")
    parser.add_argument("--contact-model", choices=("sliding", "welded", "both"), default="both",
                        help="contact model(s) whose studies are set side by side (both)")
    parser.add_argument("--out", type=non_empty_path, default="paper", help="report folder (paper)")
    parser.add_argument("--rng", type=non_negative_int, default=1)
    parser.add_argument("--workers", type=positive_int, default=None)
    parser.add_argument("--force", action="store_true",
                        help="accept fewer --runs (or --fss-runs) than the --out folder's "
                             "ensembles hold")
    parser.add_argument("--quiet", action="store_true")


def _clean_temporaries(out) -> None:
    """Remove the report's and figures' temporary files of a process that has ended.

    Called under the folder's lock, so no live process is writing them (the
    experiments' own subfolders clean themselves).  The figures are in
    ``figures/`` and one subfolder per contact model.
    """

    figures = out / "figures"
    models = [d for d in figures.iterdir() if d.is_dir() and not d.is_symlink()]
    for folder in (out, figures, *models):
        for tmp in folder.glob(TEMPORARY_GLOB):
            with contextlib.suppress(OSError):
                tmp.unlink()


def run(args) -> int:
    out = Path(args.out)
    # a report folder the study wrote before (it has figures/): one process at a time,
    # and its stale temporaries go; anything else is left to the study, which creates
    # and checks its folder once its settings are validated
    ours = (out / "figures").is_dir() and not (out / "figures").is_symlink()
    with FolderLock(out) if ours else contextlib.nullcontext():
        if ours:
            _clean_temporaries(out)
        study = run_paper_study(runs=args.runs, size=args.size, sizes=args.sizes,
                                fss_runs=args.fss_runs, fss_boundary=args.fss_boundary,
                                fss_t_max=args.fss_t_max, n_bootstrap=args.bootstrap,
                                contact_models=(("sliding", "welded")
                                                if args.contact_model == "both"
                                                else (args.contact_model,)),
                                out=out, rng=args.rng, workers=args.workers,
                                progress=not args.quiet, force=args.force)
    n = study.numbers
    for m, by_preset in study.analyses.items():
        for name in by_preset:
            r = n[m][name]
            print(f"{m:7s} {name:6s} t_c = {r['t_c']}, x = {r['onset_exponent']}, "
                  f"beta = {r['beta_paper_method']}, gamma = {r['gamma']}")
    print(f"report: {study.out / 'report.md'} and report.html")
    return 0
