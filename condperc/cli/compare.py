"""``condperc compare``: fit the model to a measured I–t curve, or predict it from an etch rate."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

HELP = "compare a measured current-versus-time curve with an experiment's model curve"


def _etch_rate(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of nm/s, got {text!r}") from None
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a positive etch rate in nm/s, got {text}")
    return value


def add_arguments(parser):
    parser.add_argument("lab", metavar="LAB.csv",
                        help="the measured curve: CSV, TSV or whitespace columns with a "
                             "header naming time and current, units in () or []")
    parser.add_argument("--run", metavar="DIR", required=True,
                        help="output folder of condperc run (summary.csv, runs.nc, params.toml)")
    parser.add_argument("--out", metavar="DIR2", default=None,
                        help="where the figures and compare.json go (default DIR/compare)")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object instead of the table")
    parser.add_argument("--etch-rate", metavar="NM_PER_S", type=_etch_rate, default=None,
                        help="known etch rate (nm/s): predict the curve with tau = v0 / rate "
                             "instead of fitting")
    parser.add_argument("--time-offset", metavar="SECONDS", type=float, default=0.0,
                        help="with --etch-rate: lab time at which the etch starts (0)")
    parser.add_argument("--time-col", metavar="NAME", default=None,
                        help="name of the time column (default: found by name)")
    parser.add_argument("--current-col", metavar="NAME", default=None,
                        help="name of the current column (default: found by name)")
    parser.add_argument("--loss", default="soft_l1",
                        choices=("soft_l1", "huber", "cauchy", "arctan", "linear"),
                        help="robust loss of the fit (soft_l1)")
    parser.add_argument("--band", default="auto", choices=("auto", "percentile", "std"),
                        help="model spread band: 10-90 %% of runs (auto, if runs.nc is "
                             "there) or mean +- 1 std")
    parser.add_argument("--no-figures", action="store_true", help="skip the figures")


def _table(result) -> str:
    from ..units import format_si

    def pm(v, e, unit):
        s = format_si(v, unit) if unit else f"{v:.5g}"
        if e == e:  # not NaN
            s += " ± " + (format_si(e, unit, 2) if unit else f"{e:.2g}")
        return s

    how = "fitted" if result.fitted else "predicted (from the etch rate, not fitted)"
    lines = [
        f"model {how}: I_lab(t) = a * I_model((t - t0) / tau)",
        f"  tau (s per etch-time unit) = {pm(result.time_scale_s, result.time_scale_s_err, 's')}",
        f"  t0  (time offset)          = {pm(result.time_offset_s, result.time_offset_s_err, 's')}",
        f"  a   (current scale)        = {pm(result.current_scale, result.current_scale_err, '')}",
        f"  R^2 = {result.r_squared:.5f} over {result.n_points} points; lab noise "
        f"{format_si(result.noise_A, 'A', 3)}; lab onset {result.lab_onset_s:.5g} s",
    ]
    if result.n_beyond_model:
        lines.append(f"  {result.n_beyond_model} lab points lie beyond the model's etch-time "
                     "range (model held at its end values there)")
    if result.outside_band:
        spans = ", ".join(f"[{a:.5g}, {b:.5g}]" for a, b in result.outside_band)
        lines.append(f"  outside the model band ({result.band}): {spans} s")
    else:
        lines.append(f"  inside the model band ({result.band}) throughout")
    return "\n".join(lines)


def run(args) -> int:
    from .. import labdata
    from .._errors import InputFileError, ParameterError
    from .._io import atomic_write_text as atomic_write

    # everything that can fail on the user's input happens before anything is written
    if args.time_offset != 0 and args.etch_rate is None:
        raise ParameterError("--time-offset: only with --etch-rate (a fit finds the offset)")
    curve = labdata.read_curve(args.lab, time_col=args.time_col, current_col=args.current_col)
    model = labdata.ModelCurve.from_folder(args.run, band=args.band)
    if args.etch_rate is not None:
        scaled = labdata.predict(model, etch_rate=args.etch_rate * 1e-9,
                                 time_offset_s=args.time_offset)
        result = labdata.compare(curve, scaled)
    else:
        result = labdata.fit(curve, model, loss=args.loss)

    out = Path(args.out) if args.out is not None else Path(args.run) / "compare"
    record = result.to_dict()
    written = {}
    try:
        if not args.no_figures:
            written = labdata.save_figures(result, out)
        else:
            out.mkdir(parents=True, exist_ok=True)
        atomic_write(out / "compare.json", json.dumps(record, indent=1) + "\n")
    except OSError as exc:
        raise InputFileError(f"{out}: cannot write the output ({exc.strerror or exc})") from None
    if args.json:
        print(json.dumps(record))
    else:
        print(f"condperc compare: {curve.source} ({curve.n_points} points, columns "
              f"{curve.columns[0]!r}, {curve.columns[1]!r}) against {model.source}")
        if curve.is_synthetic:
            print("  note: the file says its data are SYNTHETIC (not a measurement)")
        print(_table(result))
        files = ", ".join(str(p) for p in written.values())
        print(f"written: {out / 'compare.json'}" + (f", {files}" if files else ""))
    sys.stdout.flush()
    return 0
