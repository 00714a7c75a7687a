"""The array at given etch times: tips, contacts and the largest cluster."""

from __future__ import annotations

from collections.abc import Sequence

import networkx as nx
import numpy as np

from .._errors import CondpercError

__all__ = ["plot_array", "plot_snapshots"]

_WIRE = "#c9ccd1"
_BOUNDARY = "#7d8590"
_CLUSTER = "#d1495b"
_CONTACT = "#2e4057"


def _largest_cluster(run, t: float) -> set[int]:
    g = nx.Graph()
    g.add_edges_from(map(tuple, run.edges(t)))
    comps = list(nx.connected_components(g))
    return max(comps, key=len) if comps else set()


def plot_array(run, t: float, ax=None, *, highlight_largest: bool = True):
    """Draw the array of an :class:`condperc.EtchRun` at snapshot time ``t``.

    Parameters
    ----------
    run : EtchRun
        A simulated etch (tip positions are needed, so a plain
        ContactHistory is not enough).
    t : float
        One of ``run.times``.
    ax : matplotlib Axes, optional
        Where to draw; a new figure is made if omitted.
    highlight_largest : bool
        Colour the wires of the largest cluster of contacts.

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    CondpercError
        If ``run`` has no tip positions or ``t`` is not a snapshot time.

    Notes
    -----
    Tips are circles of the wire radius at their displaced positions, in
    nm; contacts present at ``t`` are segments between tip centres (in a
    periodic array, contacts across the seam are drawn at both ends);
    wires of a rigid boundary are darker.
    """
    from matplotlib.collections import EllipseCollection, LineCollection
    from matplotlib.figure import Figure

    if not hasattr(run, "tip_positions"):
        raise CondpercError("run: plot_array needs an EtchRun (with tip positions)")
    x = run.tip_positions(t) * 1e9
    p = run.params
    radius = p.radius * 1e9
    if ax is None:
        ax = Figure(figsize=(5, 5)).add_subplot()
    colours = np.array([_WIRE] * run.n_wires, dtype=object)
    r, c = np.divmod(np.arange(run.n_wires), run.cols)
    if run.boundary == "rigid":
        ring = (r == 0) | (c == 0) | (r == run.rows - 1) | (c == run.cols - 1)
        colours[ring] = _BOUNDARY
    largest = _largest_cluster(run, t) if highlight_largest else set()
    if largest:
        colours[list(largest)] = _CLUSTER
    d = 2 * radius
    ax.add_collection(EllipseCollection(
        np.full(run.n_wires, d), np.full(run.n_wires, d), np.zeros(run.n_wires),
        units="xy", offsets=x, offset_transform=ax.transData, facecolors=list(colours),
        edgecolors="none"))
    e = run.edges(t)
    if len(e):
        a, b = x[e[:, 0]], x[e[:, 1]]
        if run.boundary == "periodic":
            box = np.array([run.cols, run.rows]) * p.pitch * 1e9
            delta = b - a
            delta -= box * np.rint(delta / box)
            segs = np.concatenate([np.stack((a, a + delta), 1), np.stack((b - delta, b), 1)])
        else:
            segs = np.stack((a, b), 1)
        ax.add_collection(LineCollection(segs, colors=_CONTACT, linewidths=1.2))
    pad = p.pitch * 1e9
    ax.set_xlim(-pad, (run.cols - 1) * p.pitch * 1e9 + pad)
    ax.set_ylim(-pad, (run.rows - 1) * p.pitch * 1e9 + pad)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    size = f", largest cluster {len(largest)}" if largest else ""
    ax.set_title(f"t = {t:g}: {len(e)} contacts{size}", fontsize=9)
    return ax


def plot_snapshots(run, times: Sequence[float], *, ncols: int | None = None,
                   panel_size: float = 3.2):
    """The array at several snapshot times, one panel each (the paper's Figs. 4-5).

    Parameters
    ----------
    run : EtchRun
    times : sequence of float
        Snapshot times of ``run``.
    ncols : int, optional
        Panels per row (default: all in one row, up to 4).
    panel_size : float
        Size of one panel in inches.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    times = list(times)
    if not times:
        raise CondpercError("times: give at least one snapshot time")
    ncols = ncols or min(4, len(times))
    nrows = -(-len(times) // ncols)
    fig = Figure(figsize=(panel_size * ncols, panel_size * nrows + 0.4), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax, t in zip(axes, times, strict=False):
        plot_array(run, t, ax=ax)
    for ax in axes[len(times):]:
        ax.set_visible(False)
    p = run.params
    fig.suptitle(f"{run.rows} x {run.cols} array, {p.material}, {run.boundary} boundary "
                 f"(red: largest cluster)", fontsize=10)
    return fig
