"""Figures of an experiment: P_span(t), G(t) and I(t), snapshots, cluster sizes, a GIF."""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np

from .._errors import CondpercError

__all__ = ["draw_all", "plot_cluster_sizes", "plot_conductance", "plot_spanning", "save_gif"]


def _figure(*args, **kwargs):
    from matplotlib.figure import Figure

    return Figure(*args, **kwargs, layout="constrained")


def _save(fig, path: Path) -> None:
    from .._io import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format=path.suffix.lstrip("."))


def plot_spanning(summary, fit=None):
    """P_span(t) with its 95 % Wilson interval and the fitted onset (paper Fig. 6)."""
    fig = _figure(figsize=(5.5, 4))
    ax = fig.add_subplot()
    t = summary["t"].to_numpy()
    ax.fill_between(t, summary["p_span_low"], summary["p_span_high"], alpha=0.25,
                    color="C0", label="95 % Wilson interval")
    ax.plot(t, summary["p_span"], "o-", color="C0",
            label=f"P_span, {int(summary['runs'].iloc[0])} runs")
    if fit is not None:
        tt = np.linspace(fit.t_c, t.max(), 200)
        ax.plot(tt, fit.amplitude * (tt - fit.t_c) ** fit.exponent, "--", color="C3",
                label=(f"fit a (t - t_c)^x: t_c = {fit.t_c:.2f} ± {fit.t_c_err:.2f}, "
                       f"x = {fit.exponent:.2f} ± {fit.exponent_err:.2f}"))
    ax.set_xlabel("etch time t")
    ax.set_ylabel("spanning probability")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=8, loc="upper left")
    return fig


def plot_conductance(summary, dataset):
    """G(t) and I(t): ensemble mean, standard-deviation band and 10-90 % range."""
    fig = _figure(figsize=(10, 4))
    t = summary["t"].to_numpy()
    for ax, var, col, label in (
        (fig.add_subplot(1, 2, 1), "conductance_S", "conductance_mean_S", "conductance G (S)"),
        (fig.add_subplot(1, 2, 2), "current_A", "current_mean_A", "current I (A)"),
    ):
        values = dataset[var].values
        mean = summary[col].to_numpy()
        std = summary[col.replace("mean", "std")].to_numpy()
        lo, hi = np.percentile(values, [10, 90], axis=0)
        ax.fill_between(t, lo, hi, color="C1", alpha=0.2, label="10-90 % of runs")
        ax.fill_between(t, np.maximum(mean - std, 0), mean + std, color="C0", alpha=0.3,
                        label="mean ± std")
        ax.plot(t, mean, "o-", color="C0", label="mean")
        ax.set_xlabel("etch time t")
        ax.set_ylabel(label)
        ax.legend(fontsize=8, loc="upper left")
    fig.suptitle("the etching experiment: conductance and current across the array")
    return fig


def plot_cluster_sizes(dataset):
    """How bundling proceeds: the fraction of wires in clusters of each size over time.

    Ensemble means of ``size_fraction``, stacked by log2 size bin: single
    wires, pairs and triples (2-3), 2 x 2 bundles (4-7), bundles of bundles.
    """
    fig = _figure(figsize=(6, 4))
    ax = fig.add_subplot()
    frac = dataset["size_fraction"].values.mean(axis=0)  # (t, bin)
    t = dataset["t"].values
    used = np.nonzero(frac.max(axis=0) > 0)[0]
    labels = [("1" if b == 0 else f"{2**b}-{2**(b + 1) - 1}") for b in used]
    cmap = __import__("matplotlib").colormaps["viridis"]
    colors = [cmap(i / max(len(used) - 1, 1)) for i in range(len(used))]
    ax.stackplot(t, frac[:, used].T, labels=labels, colors=colors, alpha=0.9)
    ax.set_xlim(t.min(), t.max())
    ax.set_ylim(0, 1)
    ax.set_xlabel("etch time t")
    ax.set_ylabel("fraction of wires")
    ax.set_title(f"cluster sizes over the etch (mean of {dataset.sizes['run']} runs)")
    ax.legend(title="cluster size", fontsize=7, title_fontsize=8, loc="center left",
              bbox_to_anchor=(1.01, 0.5))
    return fig


def save_gif(run, times, path: Path) -> None:
    """An animation of one run's etch, one frame per snapshot time."""
    import matplotlib.animation as animation
    from matplotlib.figure import Figure

    from .._io import atomic_path
    from ..plotting import plot_array

    fig = Figure(figsize=(5, 5))
    ax = fig.add_subplot()

    def frame(idx):
        ax.clear()
        plot_array(run, times[idx], ax=ax)
        ax.set_title(f"etch time t = {times[idx]:g}")
        return ()

    anim = animation.FuncAnimation(fig, frame, frames=len(times), blit=False)
    with atomic_path(path) as tmp:
        anim.save(str(tmp), writer=animation.PillowWriter(fps=2), dpi=80)


def _snapshot_times(times) -> list[float]:
    times = np.asarray(times)
    wanted = [3.0, 6.0, 8.0, 13.0]  # the paper's Fig. 5
    if all(np.any(np.isclose(times, w)) for w in wanted):
        return wanted
    idx = np.unique(np.linspace(0, len(times) - 1, 4).round().astype(int))
    return [float(times[i]) for i in idx]


def draw_all(result, folder: Path) -> dict[str, Path]:
    """Draw every figure of an experiment into ``folder``; return their paths."""
    from .. import scaling

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = {}
    fit = None
    with contextlib.suppress(CondpercError):
        fit = scaling.fit_onset(result.summary["t"].to_numpy(),
                                result.summary["p_span"].to_numpy())
    figs = {
        "p_span.png": plot_spanning(result.summary, fit),
        "conductance.png": plot_conductance(result.summary, result.dataset),
        "cluster_sizes.png": plot_cluster_sizes(result.dataset),
    }
    run = result.example_run
    if run is not None:
        from ..plotting import plot_snapshots

        figs["snapshots.png"] = plot_snapshots(run, _snapshot_times(result.times))
    for name, fig in figs.items():
        _save(fig, folder / name)
        written[name] = folder / name
    if run is not None:
        save_gif(run, list(result.times), folder / "etch.gif")
        written["etch.gif"] = folder / "etch.gif"
    return written
