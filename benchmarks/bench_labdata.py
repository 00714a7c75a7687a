"""Lab curves: reading and fitting, side by side with what a user would otherwise write.

The alternative to :func:`condperc.labdata.read_curve` is ``pandas.read_csv``
(which knows nothing of units, comment styles or repairs); the alternative to
:func:`condperc.labdata.fit` is ``scipy.optimize.curve_fit`` of the same
model a · Ī((t − t0) / τ) started from the same point (plain least squares,
no robust loss, no analytic Jacobian).  Both are timed on the same SYNTHETIC
curves in the same run; the fit comparison also reports the error of the
estimates on a curve with 5 % outliers.

    PYTHONPATH=. python benchmarks/bench_labdata.py [--small]

(``--small``: every case once, on curves of at most 10 000 rows: checks the
script in seconds, measures nothing.)
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from condperc import labdata

TRUE = dict(time_scale_s=120.0, time_offset_s=60.0, current_scale=2.5)


def best_of(fn, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def bench_read(folder: Path, rows=(1_000, 10_000, 100_000), repeat: int = 5) -> None:
    import pandas as pd

    model = labdata.demo_model()
    print(f"reading a curve (CSV, 'time (min)', 'current (nA)'), best of {repeat}:")
    print(f"{'rows':>8s} {'read_curve':>11s} {'pandas.read_csv':>16s} {'ratio':>6s}")
    for n in rows:
        t = np.linspace(0.0, 1800.0, n)
        curve = labdata.synthetic_curve(model, times_s=t, noise_A=1e-5, rng=1, **TRUE)
        path = labdata.write_curve(curve, folder / f"c{n}.csv", time_unit="min",
                                   current_unit="nA")
        ours = best_of(lambda p=path: labdata.read_curve(p), repeat)
        theirs = best_of(lambda p=path: pd.read_csv(p, comment="#"), repeat)
        print(f"{n:8d} {ours * 1e3:9.1f} ms {theirs * 1e3:14.1f} ms {ours / theirs:6.1f}")


def bench_fit(repeat: int = 5) -> None:
    from scipy.optimize import curve_fit

    model = labdata.demo_model()
    truth = np.array([TRUE["time_scale_s"], TRUE["time_offset_s"], TRUE["current_scale"]])

    def f(t, tau, t0, a):
        return a * model.mean((t - t0) / tau)

    print(f"\nfitting tau, t0, a (same start: the detected onset), best of {repeat}:")
    print(f"{'points':>8s} {'outliers':>8s} {'labdata.fit':>12s} {'curve_fit':>10s} {'ratio':>6s}"
          f" {'max |err|/truth: fit':>21s} {'curve_fit':>10s}")
    for n, outliers in ((240, 0.0), (240, 0.05), (2400, 0.0), (2400, 0.05)):
        t = np.linspace(0.0, 1800.0, n)
        noise = 0.02 * 2.5e-3
        curve = labdata.synthetic_curve(model, times_s=t, noise_A=noise, rng=7,
                                        outlier_fraction=outliers, outlier_A=30 * noise,
                                        **TRUE)
        start = labdata._onset._starts(curve, model, labdata.estimate_noise(curve.current_A))[0]
        ours = best_of(lambda c=curve: labdata.fit(c, model), repeat)
        theirs = best_of(lambda c=curve, s=start: curve_fit(f, c.time_s, c.current_A, p0=s),
                         repeat)
        res = labdata.fit(curve, model)
        est = np.array([res.time_scale_s, res.time_offset_s, res.current_scale])
        popt, _ = curve_fit(f, curve.time_s, curve.current_A, p0=start)
        e_ours = np.max(np.abs(est - truth) / truth)
        e_theirs = np.max(np.abs(popt - truth) / truth)
        print(f"{n:8d} {outliers:8.0%} {ours * 1e3:9.1f} ms {theirs * 1e3:7.1f} ms "
              f"{ours / theirs:6.1f} {e_ours:21.4f} {e_theirs:10.4f}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--small", action="store_true",
                    help="every case once, at most 10 000 rows: checks the script in "
                         "seconds, measures nothing")
    args = ap.parse_args(argv)
    repeat = 1 if args.small else 5
    with tempfile.TemporaryDirectory() as tmp:
        bench_read(Path(tmp), (1_000, 10_000) if args.small else (1_000, 10_000, 100_000),
                   repeat)
    bench_fit(repeat)


if __name__ == "__main__":
    main()
