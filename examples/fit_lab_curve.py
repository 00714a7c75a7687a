"""Fit the model to a lab I–t curve: a worked example on SYNTHETIC data.

    python examples/fit_lab_curve.py                 # runs a small experiment first
    python examples/fit_lab_curve.py --run DIR       # uses a `condperc run --out DIR` folder
    python examples/fit_lab_curve.py --demo-model    # a made-up model curve (no mechanics)

No real measurement ships with condperc, and this example does not pretend to
have one.  Its "lab" curve is SYNTHETIC: it is made from the model's own mean
current, placed on a real time axis with chosen scales (τ seconds per
etch-time unit, offset t0, current scale a), with Gaussian noise added.  The
CSV it writes says so in its header comment, and the figures say so in their
titles.  Because the true scales are known, the example shows whether the
fit recovers them within its standard errors.

The default experiment (12 x 12 wires, 24 runs, a free boundary, etched
to t = 26) is small enough to run in about a minute and gives the array time
to conduct; change it with --size, --runs, --boundary and --t-max.

The synthetic curve follows the ensemble's mean current, which no single
array does: where only a few runs conduct, the mean is above zero while the
10-90 % band of single runs is still zero, and the fit reports that the
curve leaves the band there.  A measured curve is one array, so it should
lie inside the band; leaving it is a finding.

Steps: get a model curve (run an experiment, read a result folder, or take
the made-up demo curve), write the synthetic "lab" curve as
``synthetic_lab_curve.csv`` in minutes and nanoamperes (as a source meter's
export might be), read it back with :func:`condperc.labdata.read_curve`,
fit it with :func:`condperc.labdata.fit`, print the result beside the true
values, and draw the overlay and residual figures.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import condperc
from condperc import labdata

# The scales the synthetic "lab" curve is made with (what the fit should find).
TRUE_TIME_SCALE_S = 45.0  # 45 s per etch-time unit: 50 nm per unit at 1.11 nm/s
TRUE_TIME_OFFSET_S = 90.0  # the etch starts 1.5 min into the recording
TRUE_CURRENT_SCALE = 0.6  # the lab's contacts pass 0.6x the model's current
NOISE_FRACTION = 0.02  # noise sigma, as a fraction of the curve's final current
SAMPLE_EVERY_S = 5.0


def model_curve(args) -> labdata.ModelCurve:
    """The model's current curve: from a result folder, a fresh experiment, or the demo."""
    if args.run is not None:
        print(f"model: the experiment in {args.run}")
        return labdata.ModelCurve.from_folder(args.run)
    if args.demo_model:
        print("model: the made-up demo curve (labdata.demo_model), NOT computed by the "
              "mechanics")
        return labdata.demo_model()
    run_experiment = getattr(condperc, "run_experiment", None)
    if run_experiment is None:
        from condperc.experiment import run_experiment
    params = condperc.preset("paper", rows=args.size, cols=args.size,
                             boundary=args.boundary, t_max=args.t_max)
    print(f"model: running {args.runs} etch runs of a {args.size}x{args.size} array "
          f"(paper preset, {args.boundary} boundary, etch to t = {args.t_max:g}) ...")
    try:
        result = run_experiment(params, runs=args.runs, rng=args.rng,
                                out=args.out / "experiment", progress=False, figures=False)
    except ImportError as exc:
        sys.exit(f"fit_lab_curve: the experiment needs the mechanics, which is not "
                 f"installed here ({exc}); use --run DIR or --demo-model")
    return labdata.ModelCurve.from_result(result)


def current_unit(amperes: float) -> str:
    for unit, scale in (("pA", 1e-12), ("nA", 1e-9), ("uA", 1e-6), ("mA", 1e-3)):
        if abs(amperes) < 1000 * scale:
            return unit
    return "A"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, default=None,
                        help="an output folder of `condperc run` to take the model from")
    parser.add_argument("--demo-model", action="store_true",
                        help="use a made-up model curve instead of the mechanics")
    parser.add_argument("--size", type=int, default=12, help="array rows = columns (12)")
    parser.add_argument("--runs", type=int, default=24, help="ensemble size (24)")
    parser.add_argument("--boundary", default="free", choices=("free", "rigid"),
                        help="boundary of the array (free: a small array conducts sooner)")
    parser.add_argument("--t-max", type=float, default=26.0,
                        help="last etch time of the experiment (26)")
    parser.add_argument("--rng", type=int, default=1, help="seed of the experiment (1)")
    parser.add_argument("--noise-seed", type=int, default=2026, help="seed of the noise")
    parser.add_argument("--out", type=Path, default=Path("fit_lab_curve_out"),
                        help="output folder (fit_lab_curve_out)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    model = model_curve(args)
    if not np.any(model.mean_A > 0):
        print(f"fit_lab_curve: no run of the model conducts by etch time {model.t[-1]:g}, so "
              "there is no curve to fit; try a larger --t-max or --runs, or --demo-model",
              file=sys.stderr)
        return 2
    top = TRUE_CURRENT_SCALE * float(np.max(model.mean_A))
    t_last = model.t_range[1]
    times = np.arange(0.0, TRUE_TIME_OFFSET_S + TRUE_TIME_SCALE_S * t_last + 60.0,
                      SAMPLE_EVERY_S)
    synthetic = labdata.synthetic_curve(
        model, time_scale_s=TRUE_TIME_SCALE_S, time_offset_s=TRUE_TIME_OFFSET_S,
        current_scale=TRUE_CURRENT_SCALE, times_s=times, noise_A=NOISE_FRACTION * top,
        rng=args.noise_seed)
    unit = current_unit(top)
    csv = labdata.write_curve(synthetic, args.out / "synthetic_lab_curve.csv",
                              time_unit="min", current_unit=unit)
    print(f"wrote the SYNTHETIC lab curve {csv} ({synthetic.n_points} points, "
          f"time in min, current in {unit})")

    curve = labdata.read_curve(csv)
    fit = labdata.fit(curve, model)
    print("\nfit of I_lab(t) = a * I_model((t - t0) / tau) to the SYNTHETIC curve:")
    print(f"{'':8s} {'true':>10s} {'fitted':>12s} {'std error':>10s} {'z':>6s}")
    for name, true, est, err in (
        ("tau (s)", TRUE_TIME_SCALE_S, fit.time_scale_s, fit.time_scale_s_err),
        ("t0 (s)", TRUE_TIME_OFFSET_S, fit.time_offset_s, fit.time_offset_s_err),
        ("a", TRUE_CURRENT_SCALE, fit.current_scale, fit.current_scale_err),
    ):
        print(f"{name:8s} {true:10.4g} {est:12.6g} {err:10.3g} {(est - true) / err:6.2f}")
    print(f"R^2 = {fit.r_squared:.5f} over {fit.n_points} points; lab onset "
          f"{fit.lab_onset_s:.0f} s; model onset at etch time {fit.model_onset:g}")
    spans = ", ".join(f"[{a:.0f}, {b:.0f}] s" for a, b in fit.outside_band) or "none"
    print(f"outside the model band ({fit.band}): {spans}")
    if model.v0 is not None:
        rate = model.v0 / fit.time_scale_s
        print(f"implied etch rate v0 / tau = {rate * 1e9:.4g} nm/s "
              f"(true {model.v0 / TRUE_TIME_SCALE_S * 1e9:.4g} nm/s)")

    title = (f"SYNTHETIC lab curve (made from the model with {NOISE_FRACTION:.0%} noise, "
             "not a measurement)\n"
             f"true tau = {TRUE_TIME_SCALE_S:g} s, t0 = {TRUE_TIME_OFFSET_S:g} s, "
             f"a = {TRUE_CURRENT_SCALE:g}")
    figures = labdata.save_figures(fit, args.out, title=title)
    print("figures: " + ", ".join(str(p) for p in figures.values()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
