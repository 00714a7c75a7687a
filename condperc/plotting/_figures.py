"""The figures of an experiment folder, drawn by the public :mod:`condperc.plotting` functions.

``figures/`` gets, each as a 200 dpi PNG with a PDF beside it and a one-line
caption in their metadata:

- ``p_span.png``: P_span(t) with its Wilson band and the onset fit when it
  is well-posed;
- ``conductance.png``: G(t) on a linear and a log axis (current at the bias
  on the right);
- ``cluster_sizes.png``: the fraction of wires in clusters of each size;
- ``snapshots.png``: run 0 at four etch times (first contacts, first
  spanning, the end);
- ``current_map.png``: run 0 at its last time, each contact coloured by its
  current (when the array conducts);
- ``etch.gif`` (and ``etch.mp4`` with ffmpeg): run 0's etch beside its G(t).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._record import circuit_rng
from ._array import plot_snapshots
from ._current import plot_current_map
from ._ensemble import plot_cluster_sizes, plot_conductance, plot_spanning
from ._movie import save_movie
from ._style import new_figure, save_figure, style

__all__ = ["captions", "draw_all"]


def _describe(result) -> str:
    p = result.params
    runs = result.dataset.sizes["run"]
    return f"{runs} runs of a {p.rows} x {p.cols} array ({p.material}, {p.boundary} boundary)"


def captions(result) -> dict[str, str]:
    """One line per figure: what it shows, for the files' metadata."""
    d = _describe(result)
    t_end = float(result.times[-1])
    spans = bool(np.any(result.dataset["spans"].values))
    tail = "" if spans else f"; no run spans by t = {t_end:g}"
    return {
        "p_span.png": f"Spanning probability against etch time, {d}, with the 95 % Wilson "
                      f"interval{tail}.",
        "conductance.png": f"Conductance G(t) between the electrodes, linear and log, {d}: "
                           f"single runs, 10-90 % band, median and mean; current at "
                           f"{result.params.bias_voltage:g} V on the right{tail}.",
        "cluster_sizes.png": f"Fraction of wires in clusters of each size over the etch, "
                             f"mean of {d}.",
        "snapshots.png": f"Run 0 of {d} at four etch times: tips, contacts, electrodes, the "
                         "spanning or largest cluster.",
        "current_map.png": f"Run 0 of {d} at t = {t_end:g}, each contact coloured by the "
                           "current through it.",
    }


def conductance_figure(result):
    """G(t) on a linear and on a log axis, side by side, 17 cm wide."""
    with style():
        fig = new_figure(2.0, 0.8)
        lin, log = fig.subplots(1, 2)
    plot_conductance(result, ax=lin, legend=False)
    plot_conductance(result, ax=log, log=True, legend=False)
    handles, labels = lin.get_legend_handles_labels()
    if np.any(result.dataset["conductance_S"].values > 0):
        with style():
            fig.legend(handles, labels, loc="outside lower center", ncols=len(handles))
    return fig


def draw_all(result, folder: Path) -> dict[str, Path]:
    """Draw every figure of an experiment into ``folder``; return their paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    caps = captions(result)
    figs = {
        "p_span.png": plot_spanning(result).figure,
        "conductance.png": conductance_figure(result),
        "cluster_sizes.png": plot_cluster_sizes(result).figure,
    }
    run = result.example_run
    if run is not None:
        figs["snapshots.png"] = plot_snapshots(result)[0].figure
        t_end = float(run.times[-1])
        if run.boundary != "periodic" and np.any(result.dataset["conductance_S"].values[0] > 0):
            figs["current_map.png"] = plot_current_map(
                run, t_end, run=0, params=result.params, rng=circuit_rng(result.rng)).figure
    written = {}
    for name, fig in figs.items():
        for fmt, path in save_figure(fig, folder / name, caption=caps[name]).items():
            written[name if fmt == "png" else path.name] = path
    if run is not None:
        movie = save_movie(result, folder / "etch.gif")
        for key, value in movie.items():
            if key != "note":
                written[value.name] = value
    return written

