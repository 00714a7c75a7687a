"""``condperc compare``: fit the model to a measured I–t curve.

Exit status: 0 for a fit that passes the quality checks, 2 for bad input
(nothing written), 3 for a fit that converged but is no result (R² < 0.5 or
a relative standard error above 1): its figures and compare.json are
written for inspection and one line on stderr says why.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np

from .. import labdata
from .._errors import InputFileError, ParameterError
from .._io import atomic_write_text as atomic_write
from ..labdata import ModelCurve
from ..labdata._read import _read_curve
from ..plotting._style import plain
from ..units import format_si, to_si

HELP = "compare a measured current-versus-time curve with an experiment's model curve"

#: The exit status of a fit that fails the quality checks.
EXIT_POOR_FIT = 3

# How the reader's options are called on this command line (for its messages).
FLAGS = {"time_col": "--time-col", "current_col": "--current-col",
         "voltage_col": "--voltage-col", "columns": "--columns", "time_unit": "--time-unit",
         "current_unit": "--current-unit", "voltage_unit": "--voltage-unit"}


def _positive(what: str, unit: str):
    def convert(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number of {unit}, got {text!r}") from None
        if not (value > 0 and value < float("inf")):
            raise argparse.ArgumentTypeError(f"expected a positive {what} in {unit}, got {text}")
        return value

    convert.__name__ = what.replace(" ", "_")
    return convert


def _volts(text: str) -> float:

    try:
        value = to_si(text, "V", name="--bias")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--bias: ")) from None
    if not (value != 0 and abs(value) < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a non-zero voltage, got {text}")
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
    g = parser.add_argument_group("the lab file")
    g.add_argument("--time-col", metavar="NAME", default=None,
                   help="name of the time column (default: found by name)")
    g.add_argument("--current-col", metavar="NAME", default=None,
                   help="name of the current column (default: found by name)")
    g.add_argument("--voltage-col", metavar="NAME", default=None,
                   help="name of the voltage column for --quantity conductance (default: "
                        "found by name)")
    g.add_argument("--columns", metavar="time,current[,voltage]", default=None,
                   help="for a file without a header: what its columns are, in order "
                        "('-' skips one)")
    g.add_argument("--time-unit", metavar="UNIT", default=None,
                   help="unit of a time column whose header has none (s, min, h; 'excel' "
                        "for Excel serial days); timestamps need none")
    g.add_argument("--current-unit", metavar="UNIT", default=None,
                   help="unit of a current column whose header has none (A, mA, uA, nA)")
    g.add_argument("--voltage-unit", metavar="UNIT", default=None,
                   help="unit of a voltage column whose header has none (V, mV)")
    g = parser.add_argument_group("the fit")
    g.add_argument("--quantity", choices=("current", "conductance"), default="current",
                   help="fit the current I (default) or the conductance G = I/V, V from the "
                        "voltage column or --bias (the bias then drops out)")
    g.add_argument("--bias", metavar="VOLTS", type=_volts, default=None,
                   help="the lab's bias voltage (a number of volts or '50 mV'): for "
                        "--quantity conductance without a voltage column, and for the "
                        "number of parallel arrays")
    g.add_argument("--etch-rate", metavar="NM_PER_S", type=_positive("etch rate", "nm/s"),
                   default=None,
                   help="known etch rate (nm/s): hold tau = v0 / rate fixed and fit the "
                        "offset t0 and the scale a")
    g.add_argument("--time-offset", metavar="SECONDS", type=float, default=None,
                   help="hold the offset t0 (lab time at which the etch starts) fixed")
    g.add_argument("--fit-background", action="store_true",
                   help="fit a constant leakage current I_bg (etchant, template) beside "
                        "tau, t0 and a: I_lab = a I_model + I_bg")
    g.add_argument("--loss", default="soft_l1",
                   choices=("soft_l1", "huber", "cauchy", "arctan", "linear"),
                   help="robust loss of the fit (soft_l1)")
    g.add_argument("--band", default="auto", choices=("auto", "percentile", "std"),
                   help="model spread band: 10-90 %% of runs (auto, if runs.nc is there) or "
                        "mean +- 1 std")
    g.add_argument("--model-times", choices=("finest", "steps", "snapshots"), default="finest",
                   help="etch times of the model curve: every etch step dt, re-solved from "
                        "the run's contact histories (steps), the snapshots of summary.csv "
                        "(snapshots), or steps when the folder has its contacts/ and the "
                        "mean is not a coarse staircase of a few runs (finest, the default)")
    parser.add_argument("--no-figures", action="store_true", help="skip the figures")


def _pm(v, e, unit):

    s = format_si(v, unit) if unit else f"{v:.5g}"
    if e == e:  # not NaN
        s += " ± " + (format_si(e, unit, digits=2) if unit else f"{e:.2g}")
    return s


def _table(result, etch_rate_nm_s=None) -> str:
    g = result.quantity == "conductance"
    sym = "G" if g else "I"
    lines = [f"model fitted: {sym}_lab(t) = a * {sym}_model((t - t0) / tau)"
             + (", G = I/V" if g else "")]
    tau = _pm(result.time_scale_s, result.time_scale_s_err, "s")
    if "time_scale_s" in result.fixed:
        how = (f"v0 / etch rate = {result.model.v0 * 1e9:.4g} nm / {etch_rate_nm_s:g} nm/s"
               if etch_rate_nm_s is not None and result.model.v0 else "given")
        tau += f" (fixed: {how})"
    t0 = _pm(result.time_offset_s, result.time_offset_s_err, "s")
    if "time_offset_s" in result.fixed:
        t0 += " (fixed)"
    what = "conductance" if g else "current"
    for label, value in (("tau (s per etch-time unit)", tau), ("t0  (time offset)", t0),
                         (f"a   ({what} scale)", _pm(result.current_scale,
                                                     result.current_scale_err, ""))):
        lines.append(f"  {label:26s} = {value}")
    noise = (format_si(result.noise_A / result.model_bias_V, "S", digits=3) if g
             else format_si(result.noise_A, "A", digits=3))
    lines.append(f"  R^2 = {result.r_squared:.5f} over {result.n_points} points; lab noise "
                 f"{noise}; lab onset {result.lab_onset_s:.5g} s")
    m = result.model
    v0 = m.v0
    if v0:
        rate = v0 / result.time_scale_s
        lines.append(f"  time: 1 etch-time unit = v0 = {v0 * 1e9:.4g} nm of exposed wire = "
                     f"{result.time_scale_s:.5g} s in the lab (etch rate "
                     f"{rate * 1e9:.4g} nm/s)")
    onset = f"  model onset t = {result.model_onset:.4g}"
    onset += f" = {result.model_onset * v0 * 1e9:.4g} nm" if v0 else ""
    onset += (f" = {result.time_offset_s + result.model_onset * result.time_scale_s:.5g} s "
              "on the lab clock")
    if m.etch_rate and v0:
        per_t = v0 / m.etch_rate
        onset += (f"; the run's etch_rate {m.etch_rate * 1e9:.4g} nm/s makes 1 t = "
                  f"{per_t:.5g} s, so the onset {result.model_onset * per_t:.5g} s into the "
                  f"etch (tau / that = {result.time_scale_s / per_t:.4g})")
    lines.append(onset)
    lines.append(f"  model: {m.runs or '?'} runs at {m.t.size} etch times, "
                 f"t = {m.t[0]:.4g} to {m.t[-1]:.4g}")
    lines.append("  " + _parallel_line(result))
    if result.n_beyond_model:
        lines.append(f"  {result.n_beyond_model} lab points lie beyond the model's etch-time "
                     "range (model held at its end values there)")
    if result.outside_band:
        spans = ", ".join(f"[{a:.5g}, {b:.5g}]" for a, b in result.outside_band)
        lines.append(f"  outside the model band ({result.band}): {spans} s")
    else:
        lines.append(f"  inside the model band ({result.band}) throughout")
    return "\n".join(lines)


def _background_line(background) -> str:
    """The fitted leakage current, and its conductance when the bias is known."""
    line = (f"background I_bg = {_pm(background.background_A, background.background_A_err, 'A')}"
            " (subtracted in the figures)")
    if background.background_S is not None:
        line += (f"; G_bg = {_pm(background.background_S, background.background_S_err, 'S')}"
                 " in parallel with the arrays")
    return line


def _parallel_line(result) -> str:
    """What the scale a means for a macroscopic sample: model arrays in parallel."""
    m = result.model
    size = f"{m.rows} x {m.cols}" if m.rows and m.cols else "model"
    n = result.parallel_arrays
    if n is None:
        return (f"a = {result.current_scale:.4g} is not positive: no number of parallel "
                f"{size} arrays gives it")
    if result.quantity == "conductance":
        how = "conducts like"
    elif result.lab_bias_V and result.model_bias_V:
        how = (f"at {result.lab_bias_V:g} V (model {result.model_bias_V:g} V) carries the "
               "current of")
    else:
        how = "carries, at the model's bias, the current of"
    length = f" {m.cols} wires" if m.cols else " the model"
    return (f"the sample {how} about {n:.3g} {size} arrays in parallel (more if it is "
            f"longer than{length} between its electrodes)")


def run(args) -> int:
    # everything that can fail on the user's input happens before anything is written
    if args.columns is not None and (args.time_col or args.current_col):
        raise ParameterError("--columns: give either --columns or --time-col/--current-col, "
                             "not both")
    voltage_col = args.voltage_col
    if args.quantity == "conductance" and args.bias is None and voltage_col is None:
        voltage_col = "auto"
    if voltage_col is not None and args.columns is not None:
        voltage_col = None  # --columns names it
    if args.quantity == "conductance" and args.columns is not None and args.bias is None \
            and "voltage" not in args.columns:
        raise ParameterError("--quantity conductance: give --bias or a voltage column in "
                             "--columns (e.g. time,current,voltage)")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", labdata.LabDataWarning)
        curve = _read_curve(args.lab, FLAGS, time_col=args.time_col,
                            current_col=args.current_col, voltage_col=voltage_col,
                            columns=args.columns, time_unit=args.time_unit,
                            current_unit=args.current_unit, voltage_unit=args.voltage_unit,
                            stacklevel=2)
    model, model_note = _model(args.run, args.band, args.model_times)
    poor = None
    fitter = labdata.fit_background if args.fit_background else labdata.fit
    try:
        result = fitter(curve, model, loss=args.loss, quantity=args.quantity,
                        bias_voltage=args.bias,
                        etch_rate=None if args.etch_rate is None else args.etch_rate * 1e-9,
                        time_offset_s=args.time_offset)
    except labdata.PoorFitError as exc:
        result, poor = exc.result, exc
    background = None
    if args.fit_background:
        # the scales' LabFit (of the lab curve minus the background) and the background
        background, result = result, result.fit
    # the reader's warnings, one line each, without Python's source line
    for w in caught:
        if issubclass(w.category, labdata.LabDataWarning):
            print(f"condperc compare: warning: {w.message}", file=sys.stderr)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)

    out = Path(args.out) if args.out is not None else Path(args.run) / "compare"
    record = (background or result).to_dict()
    written = {}
    try:
        if not args.no_figures:
            written = labdata.save_figures(result, out, title=_title(result, poor))
        else:
            out.mkdir(parents=True, exist_ok=True)
        atomic_write(out / "compare.json", json.dumps(record, indent=1) + "\n")
    except OSError as exc:
        raise InputFileError(f"{out}: cannot write the output ({exc.strerror or exc})") from None
    files = ", ".join(str(p) for p in [out / "compare.json", *written.values()])
    if args.json:
        print(json.dumps(record))
    elif poor is None:
        print(f"condperc compare: {curve.source} ({curve.n_points} points, columns "
              f"{curve.columns[0]!r}, {curve.columns[1]!r}) against {model.source}")
        if curve.is_synthetic:
            print("  note: the file says its data are SYNTHETIC (not a measurement)")
        for note in result.curve.notes:
            if note.startswith(("time: timestamps", "conductance:")):
                print(f"  note: {note}")
        if model_note:
            print(f"  note: {model_note}")
        print(_table(result, args.etch_rate))
        if background is not None:
            print("  " + _background_line(background))
        print(f"written: {files}")
    sys.stdout.flush()
    if poor is not None:
        print(f"condperc compare: fit failed: {result.failure}; not a result (figures for "
              f"inspection: {files})", file=sys.stderr)
        return EXIT_POOR_FIT
    return 0


#: Fewest distinct values the re-solved mean current must take for ``--model-times
#: finest`` to use it: a mean of a few runs is a staircase of a few steps, whose flat
#: treads give a least-squares fit nothing to hold on to.
MIN_LEVELS = 10


def _model(folder, band: str, choice: str):
    """The model curve for ``--model-times``, and a note when ``finest`` fell back."""

    if choice != "finest":
        return ModelCurve.from_folder(folder, band=band, times=choice), None
    path = Path(folder)
    if not ((path / "manifest.json").is_file() and any((path / "contacts").glob("run-*.npz"))):
        return ModelCurve.from_folder(folder, band=band), None
    steps = ModelCurve.from_folder(folder, band=band, times="steps")
    levels = np.unique(steps.mean_A).size
    if levels >= MIN_LEVELS:
        return steps, None
    note = (f"model: the mean of {steps.runs} runs takes only {levels} values over "
            f"{steps.t.size} etch steps (a staircase); fitted on the snapshots of "
            "summary.csv instead (more runs give a finer model; --model-times steps forces it)")
    return ModelCurve.from_folder(folder, band=band), note


def _title(result, poor) -> str | None:
    """A figure title that says what the figures show when it is not the plain current fit."""
    extra = []
    if result.quantity == "conductance":
        extra.append("conductance G = I/V fitted")
    if poor is not None:
        extra.append(f"FIT FAILED: {result.failure.split(';')[0]}")
    if not extra:
        return None

    c = result.curve
    name = plain(c.source.name) if c.source is not None else "lab curve"
    head = f"SYNTHETIC data (not a measurement): {name}" if c.is_synthetic else name
    return head + "\n" + "; ".join(extra)
