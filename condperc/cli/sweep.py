"""``condperc sweep``: experiments over a grid of parameter values."""

from __future__ import annotations

from .._errors import ParameterError
from ..experiment import run_sweep
from ..experiment._sweep import sweep_points
from ._common import (
    add_mechanics_argument,
    base_from_args,
    mechanics_options_from_args,
    memory_size,
    non_empty_path,
    non_negative_int,
    positive_int,
    split_assignments,
)
from .run import _client

HELP = "run the experiment for every combination of --set key=v1,v2,... values"


def add_arguments(parser):
    parser.add_argument("--preset", default=None, help="base preset: paper (default) or gold")
    parser.add_argument("--config", metavar="FILE.toml", default=None, help="base parameters")
    parser.add_argument("--set", dest="grid", metavar="KEY=V1,V2,...", action="append",
                        default=[], required=True, help="values of one swept parameter")
    parser.add_argument("--runs", type=positive_int, default=100)
    parser.add_argument("--rng", type=non_negative_int, default=1)
    parser.add_argument("--out", type=non_empty_path, default="sweep")
    parser.add_argument("--workers", type=positive_int, default=None)
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None)
    parser.add_argument("--backend", choices=("kirchhoff", "ngspice"), default="kirchhoff")
    parser.add_argument("--figures", action="store_true", help="draw each point's figures")
    parser.add_argument("--max-memory", type=memory_size, default=None, metavar="SIZE",
                        help="memory limit of the estimate checked before the runs (16GiB)")
    parser.add_argument("--force", action="store_true",
                        help="accept fewer --runs than the point folders hold")
    parser.add_argument("--quiet", action="store_true")
    add_mechanics_argument(parser)


def parse_grid(items):

    grid = {}
    for key, values in split_assignments(items, "KEY=V1,V2,...").items():
        vals = [v.strip() for v in values.split(",")]
        if any(not v for v in vals):
            raise ParameterError(f"{key}: empty value in {values!r}")
        grid[key] = vals
    return grid


def run(args) -> int:
    base = base_from_args(args)
    grid = parse_grid(args.grid)
    mechanics_options = mechanics_options_from_args(args)

    sweep_points(base, grid)  # validate every point before anything is written
    client = _client(args.scheduler)
    try:
        table = run_sweep(base, grid, runs=args.runs, rng=args.rng, out=args.out,
                          workers=args.workers, client=client, backend=args.backend,
                          progress=not args.quiet, figures=args.figures, force=args.force,
                          max_memory=args.max_memory, mechanics_options=mechanics_options)
    finally:
        if client is not None:
            client.close()
    last = table.groupby("point").tail(1)
    cols = ["point", *[f"{k}_given" for k in grid], "p_span", "p_contact",
            "conductance_mean_S"]
    print(f"condperc sweep: {table['point'].nunique()} points x {args.runs} runs; "
          f"last etch time of each:")
    print(last[cols].to_string(index=False))
    print(f"table: {args.out}/sweep.csv")
    return 0
