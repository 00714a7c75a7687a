"""When an array first conducts: the spanning times of ensembles of several sizes.

Reads experiment folders (what ``condperc run`` or ``run_experiment`` writes,
one array size each) and takes from every run's contact history the exact
etch time at which it first spans: the formation time of the contact that
puts a wire of the first column and one of the last into one cluster (the
two electrodes), from :func:`condperc.percolation.history_stats` evaluated
at every contact time.  No sampling grid is involved, so P_span(t) is known
at every t, not only at the snapshots.

Prints, per folder: the number of runs, how many spanned within the etch,
P_span at t = 13 (the end of the paper's window), 16 and 20, the median
spanning time and the interquartile range (IQR) of the spanning times with
a bootstrap error.  At a percolation transition the rise of P_span(t)
narrows as L^(-1/nu) (nu = 4/3 for 2-D percolation), so the IQR falls with
L; a width that stays put says that the sizes are too small or that the
rise is not a critical point.  With ``--figure``, draws P_span(t) per size
and the IQR against L beside that L^(-3/4) line.  Run from the repository
root:

    python examples/spanning_times.py FOLDER [FOLDER ...] [--figure FILE]
        [--bootstrap 1000]

The README's finite-size figure (``docs/figures/spanning_times.png``) comes
from the free-boundary series ``rng`` 1, 20 runs per size to t = 24.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import condperc as cp

#: The end of the paper's window of etch times.
PAPER_WINDOW = 13.0


def spanning_times(folder: Path) -> tuple[cp.Params, np.ndarray]:
    """The parameters of an experiment folder and the spanning time of each finished run.

    A run that did not span within the etch has the time ``inf``.  A
    folder without runs, or with a run of a periodic array (no electrodes),
    is a ValueError.
    """
    files = sorted((folder / "contacts").glob("run-*.npz"))
    if not files:
        raise ValueError(f"{folder}: no runs (contacts/run-*.npz) in this folder")
    times = []
    params = None
    for f in files:
        run = cp.load_run(f)
        if run.boundary == "periodic":
            raise ValueError(f"{f}: a periodic array has no electrodes, so no spanning time")
        params = run.params
        t_on = np.asarray(run.contacts.t_on)
        spans = cp.percolation.history_stats(run, t_on).spans if t_on.size else []
        hit = np.flatnonzero(spans)
        times.append(float(t_on[hit[0]]) if hit.size else np.inf)
    return params, np.array(times)


def iqr(t: np.ndarray) -> float:
    """Interquartile range of spanning times (``inf`` for runs that did not span).

    ``inf`` if more than a quarter of the runs did not span (the upper
    quartile is then not known).  Linear interpolation between order
    statistics, as ``np.quantile``'s default.
    """
    s = np.sort(t)
    q = []
    for f in (0.25, 0.75):
        x = f * (s.size - 1)
        lo, hi = int(np.floor(x)), int(np.ceil(x))
        if not np.isfinite(s[hi]):
            return np.inf
        q.append(s[lo] + (x - lo) * (s[hi] - s[lo]))
    return float(q[1] - q[0])


def bootstrap_iqr(t: np.ndarray, n: int, rng: np.random.Generator) -> float:
    """Standard deviation of the IQR over ``n`` resamples of the runs."""
    if n == 0 or t.size < 2:
        return np.nan
    values = np.array([iqr(t[rng.integers(0, t.size, t.size)]) for _ in range(n)])
    values = values[np.isfinite(values)]
    return float(values.std(ddof=1)) if values.size > 1 else np.nan


def draw(rows, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
    t_end = max(p.t_max for p, _, _, _ in rows)
    left.axvspan(0.0, PAPER_WINDOW, color="0.92", zorder=0, label="paper's window t ≤ 13")
    for params, t, _, _ in rows:
        n = t.size
        x = np.sort(t[np.isfinite(t)])
        left.step(np.concatenate(([0.0], x, [t_end])),
                  np.concatenate(([0.0], np.arange(1, x.size + 1) / n, [x.size / n])),
                  where="post", label=f"{params.rows} × {params.cols} ({n} runs)")
    left.set(xlim=(0.0, t_end), ylim=(0.0, 1.02), xlabel="etch time t (v0 per unit)",
             ylabel="P_span (fraction of runs spanned by t)")
    left.legend(fontsize=8, loc="upper left")
    sizes = np.array([p.rows for p, _, _, _ in rows], float)
    widths = np.array([w for _, _, w, _ in rows])
    errors = np.array([e for _, _, _, e in rows])
    ok = np.isfinite(widths)
    right.errorbar(sizes[ok], widths[ok], yerr=errors[ok], fmt="o-", capsize=3,
                   label="IQR of the spanning times (bootstrap error)")
    if ok.any():
        k = int(np.flatnonzero(ok)[0])
        ref = widths[k] * (sizes / sizes[k]) ** -0.75
        right.plot(sizes, ref, "k--", label="∝ L^(-3/4): 2-D percolation (ν = 4/3)")
    right.set(xscale="log", yscale="log", xlabel="array size L (wires per side)",
              ylabel="IQR of the spanning times (etch time)")
    right.set_xticks(sizes, [f"{s:g}" for s in sizes])
    right.xaxis.set_minor_formatter(NullFormatter())
    right.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    right.yaxis.set_major_formatter(ScalarFormatter())
    right.yaxis.set_minor_formatter(NullFormatter())
    right.legend(fontsize=8)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def main(argv=None) -> list:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+", type=Path, help="experiment folders, one per size")
    ap.add_argument("--figure", type=Path, help="write the figure here (PNG)")
    ap.add_argument("--bootstrap", type=int, default=1000,
                    help="resamples for the IQR's error (default 1000)")
    args = ap.parse_args(argv)
    if args.bootstrap < 0:
        ap.error(f"--bootstrap: must be >= 0, got {args.bootstrap}")
    rng = np.random.default_rng(0)
    rows = []
    for folder in args.folders:
        try:
            params, t = spanning_times(folder)
        except ValueError as exc:  # bad input: one line, exit status 2, nothing drawn
            ap.exit(2, f"{ap.prog}: {exc}\n")
        rows.append((params, t, iqr(t), bootstrap_iqr(t, args.bootstrap, rng)))
    rows.sort(key=lambda r: r[0].rows * r[0].cols)
    print(f"{'array':>9} {'runs':>4} {'spanned':>7} {'P(13)':>6} {'P(16)':>6} {'P(20)':>6} "
          f"{'median t':>8} {'IQR':>11}")
    for params, t, width, err in rows:
        print(f"{params.rows:>4} x {params.cols:<3} {t.size:4d} {np.isfinite(t).sum():7d} "
              f"{np.mean(t <= 13):6.2f} {np.mean(t <= 16):6.2f} {np.mean(t <= 20):6.2f} "
              f"{np.median(t):8.2f} {width:5.2f} ± {err:4.2f}")
    if args.figure is not None:
        draw(rows, args.figure)
        print(f"figure: {args.figure}")
    return rows


if __name__ == "__main__":
    main()
