"""``condperc run``: the virtual etch-conductance experiment."""

from __future__ import annotations

import sys
from pathlib import Path

from .._errors import BackendUnavailableError, CondpercError, ParameterError
from ..experiment import run_experiment
from ..units import format_si
from ._common import (
    add_mechanics_argument,
    add_param_arguments,
    caused_by_interrupt,
    etch_times,
    mechanics_options_from_args,
    memory_size,
    non_empty_path,
    non_negative_int,
    params_from_args,
    positive_int,
)

HELP = "run the virtual etch experiment: an ensemble of etch runs, P_span(t), G(t), I(t)"


def add_arguments(parser):
    add_param_arguments(parser)
    parser.add_argument("--runs", type=positive_int, default=100, help="ensemble size (100)")
    parser.add_argument("--rng", type=non_negative_int, default=1, help="root seed (1)")
    parser.add_argument("--times", type=etch_times, default=None, metavar="T,...|START:STOP:STEP",
                        help="snapshot etch times, e.g. 1,2,5.5 or 0.25:20:0.25 (stop "
                             "included); at most t_max (default: every integer 1..t_max)")
    parser.add_argument("--out", type=non_empty_path, default="out", help="output folder (out)")
    parser.add_argument("--workers", type=positive_int, default=None,
                        help="local worker processes (default: serial)")
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="run on the Dask cluster at ADDRESS (tcp://host:8786)")
    parser.add_argument("--backend", choices=("kirchhoff", "ngspice"), default="kirchhoff")
    parser.add_argument("--no-figures", action="store_true", help="skip the figures")
    parser.add_argument("--max-memory", type=memory_size, default=None, metavar="SIZE",
                        help="memory limit of the estimate checked before the runs (16GiB)")
    parser.add_argument("--force", action="store_true",
                        help="accept fewer --runs than the --out folder holds")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    add_mechanics_argument(parser)


def _sheet(row) -> str:
    """The mean sheet conductance of a summary row, in S/sq (a summary without it: '-')."""

    value = getattr(row, "sheet_conductance_mean_S_sq", None)
    return "-" if value is None else format_si(value, "S", digits=3) + "/sq"


def summary_table(summary) -> str:
    """The summary as printed: with a ``time (s)`` column when it has ``time_s``."""

    seconds = "time_s" in summary
    head = (f"{'t':>5s} " + (f"{'time (s)':>9s} " if seconds else "")
            + f"{'P_span':>7s} {'95 % interval':>15s} {'p':>6s} {'S':>7s} "
            f"{'G mean':>10s} {'G_sheet':>11s} {'I mean':>10s}")
    lines = [head]
    for row in summary.itertuples():
        lines.append(
            f"{row.t:5g} " + (f"{row.time_s:9.4g} " if seconds else "")
            + f"{row.p_span:7.3f}  [{row.p_span_low:5.3f}, {row.p_span_high:5.3f}] "
            f"{row.p_contact:6.3f} {row.mean_size:7.2f} "
            f"{format_si(row.conductance_mean_S, 'S', digits=3):>10s} "
            f"{_sheet(row):>11s} "
            f"{format_si(row.current_mean_A, 'A', digits=3):>10s}")
    return "\n".join(lines)


def kept_runs(out, runs: int) -> str:
    """What an interrupted experiment left in ``out``: its finished runs, to resume from."""

    folder = Path(out)
    finished = sum(1 for p in folder.glob("runs/run-[0-9][0-9][0-9][0-9][0-9].npz")
                   if int(p.stem[4:]) < runs)
    return (f"{finished} of {runs} runs are saved in {folder}; the same command resumes "
            "from them")


def _client(address):
    if address is None:
        return None

    try:
        from dask.distributed import Client  # optional dependency
    except ImportError:
        raise BackendUnavailableError(
            "--scheduler needs dask.distributed: pip install 'condperc[distributed]'") from None
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError, TypeError) as exc:  # ValueError: a bad address
        raise CondpercError(f"--scheduler: cannot reach {address} ({exc})") from None


def run(args) -> int:
    params = params_from_args(args)
    mechanics_options = mechanics_options_from_args(args)
    if args.times is not None and args.times[-1] > params.t_max:

        last = f"{args.times[-1]:g}"
        raise ParameterError(f"--times: {last} is beyond t_max = {params.t_max:g}; "
                             f"add --set t_max={last}")
    client = _client(args.scheduler)
    try:
        result = run_experiment(params, runs=args.runs, rng=args.rng, times=args.times,
                                backend=args.backend, mechanics_options=mechanics_options,
                                workers=args.workers, client=client, out=args.out,
                                progress=not args.quiet, figures=not args.no_figures,
                                force=args.force, max_memory=args.max_memory)
    except (KeyboardInterrupt, SystemError) as exc:
        # Ctrl-C in a compiled kernel arrives as a SystemError: it too keeps the runs
        if isinstance(exc, SystemError) and not caused_by_interrupt(exc):
            raise
        raise KeyboardInterrupt(kept_runs(args.out, args.runs)) from None
    finally:
        if client is not None:
            client.close()
    print(f"condperc run: {args.runs} runs of a {params.rows}x{params.cols} array "
          f"({params.material}), seed {args.rng}, backend {args.backend}")
    print(summary_table(result.summary))
    t = result.timings
    if t:
        print("mean time per run: " + ", ".join(f"{k} {v:.3f} s" for k, v in t.items()))
    out = result.out
    print(f"data: {out / 'summary.csv'}, {out / 'runs.nc'}, {out / 'contacts'}/")
    if not args.no_figures:
        print(f"figures: {out / 'figures'}/")
    sys.stdout.flush()
    return 0
