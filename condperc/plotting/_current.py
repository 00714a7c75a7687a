"""Where the current flows: the contacts of an array coloured by their current."""

from __future__ import annotations

import os

import numpy as np

from .._errors import CondpercError
from .._record import open_result_run
from ..circuit import build_network, solve
from ._array import _frame, _segments, draw_wires, wire_colours
from ._data import as_run
from ._style import SEQUENTIAL, new_figure, note, si_format, si_log_axis, style

__all__ = ["contact_currents", "plot_current_map"]


def contact_currents(run, t: float, *, params=None, rng=None, network=None, solution=None):
    """Current (A) through each contact present at ``t``, from a circuit solution.

    Parameters
    ----------
    run : ContactHistory
    t : float
    params : Params, optional
        Electrical parameters (default ``run.params``).
    rng : int or Generator, optional
        Seed of the contact-resistance draws, as for
        :func:`condperc.circuit.build_network`.
    network, solution : optional
        A network of ``run`` at ``t`` and its solution; built and solved
        (Kirchhoff backend) when omitted.

    Returns
    -------
    currents : ndarray, shape (M,)
        Signed current through contacts ``run.edges(t)``, from ``i`` to
        ``j``; 0 inside an electrode's merged column and in floating
        islands.
    network, solution
    """
    if network is None:
        network = build_network(run, t, params, rng=rng)
    if solution is None:
        p = params if params is not None else getattr(run, "params", None)
        solution = solve(network, bias_voltage=None if p is None else p.bias_voltage)
    e = run.edges(t)
    nodes = network.node_of_wire[e] if len(e) else np.empty((0, 2), np.int64)
    live = nodes[:, 0] != nodes[:, 1]
    n_live = int(live.sum())
    # build_network puts the contacts first, in contact order, without the merged ones
    if not np.array_equal(network.edges[:n_live], nodes[live]):
        raise CondpercError("network: does not start with the contacts of this run at t")
    out = np.zeros(len(e))
    out[live] = np.asarray(solution.currents)[:n_live]
    return out, network, solution


def plot_current_map(data, t: float | None = None, *, ax=None, run: int | None = None,
                     params=None,
                     rng=None, network=None, solution=None, floor: float = 1e-4,
                     colorbar: bool = True, **style_kw):
    """Where the current flows: each contact coloured by the current through it.

    The circuit of the contacts present at ``t`` is solved with the bias
    ``bias_voltage`` (or ``solution`` is used), and each contact is drawn
    as a segment coloured by ``|I|`` on a logarithmic scale; contacts that
    carry less than ``floor`` of the largest current (dead ends, islands)
    are thin and grey.  Wires are drawn as in :func:`plot_array`.

    Parameters
    ----------
    data : EtchRun, ExperimentResult or path
    t : float, optional
        Snapshot time (default: the last).
    ax : matplotlib Axes, optional
    run : int, optional
        Which run of an experiment (as :func:`plot_array`).
    params, rng, network, solution
        As :func:`contact_currents`.  For a run of an experiment folder the
        contact resistances are redrawn as the experiment drew them.
    floor : float
        Relative current below which a contact counts as carrying none.
    colorbar : bool
        Add a colour bar of ``|I|``.
    **style_kw
        Passed to the coloured ``LineCollection``.

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    CondpercError
        If ``data`` is not a result, a run or the folder of one.
    ParameterError
        If nothing conducts at ``t`` (no spanning cluster).

    See Also
    --------
    contact_currents : The currents it draws.
    plot_array : The same array without currents.

    Examples
    --------
    A 3 x 3 array with a free boundary, which spans by t = 12:

    >>> import condperc as cp
    >>> from condperc import plotting
    >>> run = cp.simulate_etch(cp.preset("paper", rows=3, cols=3, boundary="free", t_max=12),
    ...                        rng=3, times=[12.0])
    >>> print(plotting.plot_current_map(run, 12.0).get_title())
    t = 12: current through each contact
    G = 15.3 mS, I = 1.53 mA at 100 mV
    """
    from matplotlib.collections import (
        LineCollection,  # lazy: matplotlib loads with the first figure
    )
    from matplotlib.colors import LogNorm  # lazy: matplotlib loads with the first figure

    if rng is None and isinstance(data, (str, os.PathLike)):
        index = 0 if run is None else run
        r, params_run, rng = open_result_run(data, index)
        params = params or params_run
    else:
        r, index = as_run(data, run)
    t = float(r.times[-1]) if t is None else float(t)
    current, network, solution = contact_currents(r, t, params=params, rng=rng,
                                                  network=network, solution=solution)
    x = r.tip_positions(t) * 1e9
    e = r.edges(t)
    mag = np.abs(current)
    top = float(mag.max()) if mag.size else 0.0
    with style():
        if ax is None:
            ax = new_figure(1.0, 1.05).add_subplot()
        draw_wires(ax, r, x, wire_colours(r))
        segs = _segments(r, x, e) if len(e) else np.empty((0, 2, 2))
        mags = np.concatenate([mag, mag]) if r.boundary == "periodic" else mag
        flowing = mags > floor * top if top > 0 else np.zeros(len(mags), bool)
        if (~flowing).any():
            ax.add_collection(LineCollection(segs[~flowing], colors="0.45", linewidths=0.5,
                                             zorder=2))
        mappable = None
        if flowing.any():
            norm = LogNorm(vmin=floor * top, vmax=top)
            kw = dict(cmap=SEQUENTIAL, norm=norm, linewidths=1.8, zorder=3)
            kw.update(style_kw)
            lc = LineCollection(segs[flowing], **kw)
            lc.set_array(mags[flowing])
            ax.add_collection(lc)
            mappable = lc
        _frame(ax, r, electrodes=True, scale_bar=True)
        who = f"run {index}, " if index is not None else ""
        ax.set_title(f"{who}t = {t:g}: current through each contact\n"
                     f"G = {si_format(solution.conductance, 'S')}, "
                     f"I = {si_format(solution.current, 'A')} at "
                     f"{si_format(solution.voltage, 'V')}")
        if mappable is not None and colorbar:
            cb = ax.figure.colorbar(mappable, ax=ax, shrink=0.8, pad=0.02)
            si_log_axis(cb.ax.yaxis, "A", (floor * top, top))
            cb.set_label("|current through contact|")
        if mappable is None:
            note(ax, "no current: no cluster joins the electrodes")
    return ax
