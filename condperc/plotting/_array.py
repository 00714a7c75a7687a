"""The array at given etch times: tips, contacts, clusters, electrodes."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .._deprecation import keyword_only
from .._errors import CondpercError
from ._data import as_run
from ._style import OKABE_ITO, new_figure, plain, style

__all__ = ["plot_array", "plot_snapshots", "snapshot_times"]

WIRE = "#c9ccd1"
BOUNDARY = "#5f6670"
LARGEST = OKABE_ITO["orange"]
SPANNING = OKABE_ITO["blue"]
CONTACT = "#1a1a1a"
ELECTRODE = OKABE_ITO["yellow"]


def _components(run, t: float) -> np.ndarray:
    """Cluster label of every wire at ``t`` (connected components of the contacts)."""

    e = run.edges(t)
    n = run.n_wires
    a = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)) if len(e) else \
        coo_matrix((n, n))
    return connected_components(a, directed=False)[1]


def cluster_roles(run, t: float) -> tuple[np.ndarray, np.ndarray]:
    """Boolean masks over the wires: in a spanning cluster; in the largest cluster.

    A cluster spans when it holds a wire of the first and of the last column
    (the two electrodes); a periodic array has no spanning clusters.
    """
    labels = _components(run, t)
    counts = np.bincount(labels)
    largest = labels == np.argmax(counts) if counts.max() > 1 else np.zeros(run.n_wires, bool)
    spanning = np.zeros(run.n_wires, bool)
    if run.boundary != "periodic" and run.cols > 1:
        col = np.arange(run.n_wires) % run.cols
        both = np.intersect1d(labels[col == 0], labels[col == run.cols - 1])
        spanning = np.isin(labels, both)
    return spanning, largest


def _nice_length(span_nm: float) -> float:
    for v in (5000, 2000, 1000, 500, 200, 100, 50, 20, 10, 5, 2, 1):
        if v <= span_nm:
            return float(v)
    return 1.0


def _segments(run, x: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Contact segments between tip centres (nm); across a periodic seam, drawn at both ends."""
    a, b = x[e[:, 0]], x[e[:, 1]]
    if run.boundary != "periodic":
        return np.stack((a, b), 1)
    box = np.array([run.cols, run.rows]) * run.params.pitch * 1e9
    delta = b - a
    delta -= box * np.rint(delta / box)
    return np.concatenate([np.stack((a, a + delta), 1), np.stack((b - delta, b), 1)])


def _frame(ax, run, *, electrodes: bool, scale_bar: bool) -> None:
    """Electrodes beside the first and last columns, a scale bar below, limits and aspect."""
    from matplotlib.patches import Rectangle  # lazy: matplotlib loads with the first figure

    pitch = run.params.pitch * 1e9
    radius = run.params.radius * 1e9
    width = (run.cols - 1) * pitch
    height = (run.rows - 1) * pitch
    has_electrodes = electrodes and run.boundary != "periodic"
    side = 1.15 * pitch if has_electrodes else pitch
    bottom = 1.9 * pitch if scale_bar else pitch
    if has_electrodes:
        w = 0.3 * pitch
        for x0, sign in ((-radius - 0.25 * pitch - w, "+V"), (width + radius + 0.25 * pitch,
                                                               "0 V")):
            ax.add_patch(Rectangle((x0, -radius), w, height + 2 * radius, fc=ELECTRODE,
                                   ec="0.2", lw=0.6, zorder=0))
            ax.text(x0 + w / 2, height + radius + 0.15 * pitch, sign, ha="center",
                    va="bottom", fontsize=6.5)
    if scale_bar:
        length = _nice_length(0.3 * (width + pitch))
        y = -radius - 0.9 * pitch
        ax.plot([0, length], [y, y], "-", color="k", lw=2, solid_capstyle="butt")
        ax.text(length / 2, y - 0.15 * pitch, f"{length:g} nm", ha="center", va="top",
                fontsize=6.5)
    ax.set_xlim(-side - radius, width + side + radius)
    ax.set_ylim(-bottom - radius, height + pitch * (1.0 if has_electrodes else 0.6) + radius)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for s in ax.spines.values():
        s.set_visible(False)


def wire_colours(run) -> np.ndarray:
    """Colour of every wire: light grey, dark grey for the wires of a rigid boundary."""
    n = run.n_wires
    colours = np.array([WIRE] * n, dtype=object)
    row, col = np.divmod(np.arange(n), run.cols)
    if run.boundary == "rigid":
        colours[(row == 0) | (col == 0) | (row == run.rows - 1) | (col == run.cols - 1)] = BOUNDARY
    return colours


def draw_wires(ax, run, x: np.ndarray, colours) -> None:
    """The tips as circles of the wire radius at positions ``x`` (nm)."""
    from matplotlib.collections import (
        EllipseCollection,  # lazy: matplotlib loads with the first figure
    )

    n = run.n_wires
    d = 2 * run.params.radius * 1e9
    ax.add_collection(EllipseCollection(
        np.full(n, d), np.full(n, d), np.zeros(n), units="xy", offsets=x,
        offset_transform=ax.transData, facecolors=list(colours), edgecolors="none", zorder=1))


def legend_handles(run, *, spanning: bool, largest: bool, electrodes: bool = True):
    """Legend entries for what :func:`plot_array` draws."""
    from matplotlib.lines import Line2D  # lazy: matplotlib loads with the first figure
    from matplotlib.patches import Patch  # lazy: matplotlib loads with the first figure

    def dot(colour, label):
        return Line2D([], [], ls="none", marker="o", ms=5, mfc=colour, mec="none", label=label)

    h = [dot(WIRE, "wire (tip)")]
    if run.boundary == "rigid":
        h.append(dot(BOUNDARY, "rigid boundary (fixed)"))
    if spanning:
        h.append(dot(SPANNING, "spanning cluster"))
    if largest:
        h.append(dot(LARGEST, "largest cluster"))
    h.append(Line2D([], [], color=CONTACT, lw=1, label="contact"))
    if electrodes and run.boundary != "periodic":
        h.append(Patch(fc=ELECTRODE, ec="0.2", lw=0.6, label="electrode"))
    return h


def plot_array(data, t: float | None = None, *, ax=None, run: int | None = None,
               highlight: bool = True, electrodes: bool = True, scale_bar: bool = True,
               legend: bool = True, title: str | None = None, **style_kw):
    """Draw the array of one etch run at snapshot time ``t``.

    Tips are circles of the wire radius at their displaced positions (nm);
    contacts present at ``t`` are segments between tip centres; the
    clusters that join the first and the last column (the electrodes) are
    blue, otherwise the largest cluster is orange; the wires of a rigid
    boundary are dark grey.  The electrodes are drawn beside the first and
    the last column, with a scale bar in nm below the array.

    Parameters
    ----------
    data : EtchRun, ExperimentResult or path
        A simulated etch, an experiment (its run ``run``) or its folder.
        A plain ContactHistory has no tip positions and is refused.
    t : float, optional
        One of the run's snapshot times (default: the last).
    ax : matplotlib Axes, optional
    run : int, optional
        Which run of an experiment to draw (default 0), named in the title;
        for an EtchRun, only the number to name.
    highlight : bool
        Colour the spanning or the largest cluster.
    electrodes, scale_bar, legend : bool
        Draw the electrodes, a scale bar, and a legend below the array.
    title : str, optional
        Replaces the default title (run, time, contacts, spanning).
    **style_kw
        Passed to the contact ``LineCollection``.

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    CondpercError
        If the run has no tip positions or ``t`` is not a snapshot time.

    See Also
    --------
    plot_snapshots : Several times side by side.
    plot_current_map : The contacts coloured by their current.

    Examples
    --------
    >>> import condperc as cp
    >>> from condperc import plotting
    >>> run = cp.simulate_etch(cp.preset("paper", rows=5, cols=5, t_max=3), rng=4, times=[1.0, 2.0, 3.0])
    >>> plotting.plot_array(run, 3.0).get_title()
    't = 3: 0 contacts, no clusters'
    """
    from matplotlib.collections import (
        LineCollection,  # lazy: matplotlib loads with the first figure
    )

    r, index = as_run(data, run)
    t = float(r.times[-1]) if t is None else float(t)
    x = r.tip_positions(t) * 1e9
    with style():
        if ax is None:
            ax = new_figure(1.0, 1.05).add_subplot()
        colours = wire_colours(r)
        spanning, largest = cluster_roles(r, t)
        if highlight:
            if spanning.any():
                colours[spanning] = SPANNING
            else:
                colours[largest] = LARGEST
        draw_wires(ax, r, x, colours)
        e = r.edges(t)
        if len(e):
            kw = dict(colors=CONTACT, linewidths=0.9, zorder=2)
            kw.update(style_kw)
            ax.add_collection(LineCollection(_segments(r, x, e), **kw))
        _frame(ax, r, electrodes=electrodes, scale_bar=scale_bar)
        if title is None:
            who = f"run {index}, " if index is not None else ""
            state = (f"spans ({int(spanning.sum())} wires)" if spanning.any() else
                     f"largest cluster {int(largest.sum())}" if largest.any() else "no clusters")
            title = f"{who}t = {t:g}: {len(e)} contacts, {state}"
        ax.set_title(title)
        if legend:
            ax.legend(handles=legend_handles(r, spanning=highlight and spanning.any(),
                                             largest=highlight and not spanning.any()
                                             and largest.any(), electrodes=electrodes),
                      loc="upper center", bbox_to_anchor=(0.5, 0.0), ncols=3,
                      handlelength=1.2, columnspacing=1.0)
    return ax


@keyword_only("n")
def snapshot_times(run, *, n: int = 4) -> list[float]:
    """``n`` snapshot times that show the etch: first contacts, spanning, the end.

    From the run's own snapshots: the first time with a contact, the last
    time before the array first spans and the first time it spans (when it
    does), and the last time, filled up with evenly spaced times between.
    The paper's Fig. 5 times (3, 6, 8, 13) are used when the run has them,
    ends at 13 and never spans.

    Parameters
    ----------
    run : EtchRun or ContactHistory
        The etch.
    n : int, optional
        How many times at most.

    Returns
    -------
    list of float
        Snapshot times of ``run``, increasing.

    Raises
    ------
    AttributeError
        If ``run`` is not a contact history.

    See Also
    --------
    plot_snapshots : Draws them.

    Examples
    --------
    >>> import condperc as cp
    >>> from condperc import plotting
    >>> run = cp.simulate_etch(cp.preset("paper", rows=5, cols=5, t_max=3), rng=4, times=[1.0, 2.0, 3.0])
    >>> plotting.snapshot_times(run)
    [1.0, 2.0, 3.0]
    """
    times = np.asarray(run.times, dtype=float)
    if times.size <= n:
        return [float(v) for v in times]
    counts = np.array([run.contacts.count_at(v) for v in times])
    paper = [3.0, 6.0, 8.0, 13.0]
    spans = np.array([cluster_roles(run, v)[0].any() for v in times])
    if n == 4 and times[-1] == 13.0 and not spans.any() and \
            all(np.any(np.isclose(times, w)) for w in paper):
        return paper
    first = int(np.argmax(counts > 0)) if counts.any() else 0
    last = times.size - 1
    # the first time with a contact, or the one before it when that is the last time
    keep = [min(first, last - 1), last]
    if spans.any():
        keep.append(int(np.argmax(spans)))
    keep = sorted(set(keep[:n]))
    while len(keep) < n:  # fill the widest gap with its midpoint
        gaps = np.diff(keep)
        g = int(np.argmax(gaps))
        if gaps[g] < 2:
            break
        keep.insert(g + 1, keep[g] + int(gaps[g]) // 2)
    return [float(times[k]) for k in keep]


def plot_snapshots(data, times: Sequence[float] | None = None, *, ax=None,
                   run: int | None = None,
                   ncols: int | None = None, **kwargs):
    """The array at several snapshot times, one panel each (the paper's Figs. 4-5).

    Parameters
    ----------
    data : EtchRun, ExperimentResult or path
    times : sequence of float, optional
        Snapshot times; default :func:`snapshot_times` (first contacts,
        first spanning, the end).
    ax : sequence of matplotlib Axes, optional
        One per time; a new figure (one row of up to 4 panels per 17 cm)
        is made if omitted, with one legend for all panels.
    run : int, optional
        Which run of an experiment to draw (as :func:`plot_array`).
    ncols : int, optional
        Panels per row of a new figure (default up to 4).
    **kwargs
        Passed to :func:`plot_array`.

    Returns
    -------
    ndarray of matplotlib Axes
        One per time.

    Raises
    ------
    CondpercError
        If ``data`` is not a result, a run or the folder of one.

    See Also
    --------
    snapshot_times : The default times.
    plot_array : One panel.

    Examples
    --------
    >>> import condperc as cp
    >>> from condperc import plotting
    >>> run = cp.simulate_etch(cp.preset("paper", rows=5, cols=5, t_max=3), rng=4, times=[1.0, 2.0, 3.0])
    >>> axes = plotting.plot_snapshots(run, [1.0, 3.0])
    >>> len(axes)
    2
    """
    r, index = as_run(data, run)
    times = snapshot_times(r) if times is None else [float(v) for v in times]
    if not times:
        raise CondpercError("times: give at least one snapshot time")
    with style():
        if ax is None:
            ncols = ncols or min(4, len(times))
            nrows = -(-len(times) // ncols)
            fig = new_figure(0.5 * ncols, 0.5 * nrows * (r.rows + 3) / (r.cols + 2.4) + 0.18)
            axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
            for a in axes[len(times):]:
                a.set_visible(False)
            own = True
        else:
            axes = np.atleast_1d(np.asarray(ax, dtype=object)).ravel()
            if len(axes) != len(times):
                raise CondpercError(f"ax: need one Axes per time ({len(times)}), "
                                    f"got {len(axes)}")
            fig, own = axes[0].figure, False
        any_span = any_largest = False
        for a, t in zip(axes, times, strict=False):
            plot_array(r, t, ax=a, run=index, legend=False, **kwargs)
            a.set_title(f"t = {t:g}:" + a.get_title().split(":", 1)[1].replace(
                " contacts,", " contacts,\n"), fontsize=7)
            s, lg = cluster_roles(r, t)
            any_span |= bool(s.any())
            any_largest |= bool(lg.any() and not s.any())
        if own:
            p = r.params
            who = f"run {index}: " if index is not None else ""
            fig.suptitle(f"{who}{r.rows} × {r.cols} array, {plain(p.material)}, {r.boundary} "
                         "boundary", fontsize=8)
            fig.legend(handles=legend_handles(r, spanning=any_span, largest=any_largest),
                       loc="outside lower center", ncols=6, handlelength=1.2,
                       columnspacing=1.0)
    return axes[: len(times)]
