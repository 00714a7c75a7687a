"""Electrode layouts: two bus bars, four-point, van der Pauw; and sheet conductance.

``Params.electrodes`` picks how the array is measured:

``"edges"``
    Two bus bars on the first and the last column (:func:`build_network`);
    G is the two-terminal conductance.
``"four_point"``
    Current through the same two bus bars; the voltage is sensed by two
    ideal voltmeter lines on the inner columns ``c1, c2`` of
    :func:`sense_columns`.  A sense line touches every wire of its column
    through an equal, very large resistance, so it draws no current and
    reads the mean potential of the column's wires that are joined to an
    electrode.  G = I / (V_c1 - V_c2): the electrode resistances in series
    with the current are not in it.
``"van_der_pauw"``
    Four contacts on the corners A = (0, 0), B = (0, cols-1),
    C = (rows-1, cols-1), D = (rows-1, 0), each touching the
    ``corner_contact_size`` x ``corner_contact_size`` block of wires there
    through ``electrode_resistance`` (1: point contacts on the corner
    wires; a probe reads the mean potential of its block).  R1 = (V_D - V_C) / I_AB and R2 = (V_A - V_D)
    / I_BC; the sheet resistance R_s solves van der Pauw's equation
    exp(-pi R1 / R_s) + exp(-pi R2 / R_s) = 1 (L. J. van der Pauw, Philips
    Res. Rep. 13, 1, 1958), numerically (:func:`van_der_pauw_sheet_resistance`).
    G = 1 / R_s.

The sheet conductance of every layout is in S per square: G (cols - 1) /
rows for the bus bars (a uniform lattice of bond conductance g gives g),
G (c2 - c1) / rows for four-point, 1 / R_s for van der Pauw.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .._deprecation import warn_deprecated
from .._errors import CondpercError
from .._history import ContactHistory
from ._dispatch import solve
from ._netlist import _node_names, deck_text
from ._network import (
    ResistorNetwork,
    _default_params,
    _wire_resistance,
    build_network,
    contact_resistances,
    tunnel_pairs,
)
from ._options import bias_voltage_of

_UNSET = object()

__all__ = ["LAYOUTS", "SENSE_RESISTANCE", "Measurement", "corner_blocks", "layout_decks",
           "measure", "sense_columns", "sheet_factor", "van_der_pauw_sheet_resistance"]

LAYOUTS = ("edges", "four_point", "van_der_pauw")

#: Resistance (ohm) from a four-point sense line to each wire of its column in
#: an exported deck: an electrometer's input, so that the line draws no
#: current that matters (1e-10 of the array's, for ~100 ohm junctions).
SENSE_RESISTANCE = 1e12


def sense_columns(cols: int) -> tuple[int, int]:
    """The four-point sense columns: a quarter of the way in from each bus bar.

    ``c1 = max(1, round((cols - 1) / 4))`` and ``c2 = cols - 1 - c1``; needs
    ``cols >= 4`` so that both lie strictly inside and ``c2 > c1``.

    Parameters
    ----------
    cols : int
        Columns of the array.

    Returns
    -------
    (int, int)
        The two sense columns ``c1 < c2``.

    Raises
    ------
    CondpercError
        For fewer than 4 columns.

    See Also
    --------
    measure : the four-point measurement that reads these columns.
    sheet_factor : the squares between them.

    Examples
    --------
    >>> from condperc.circuit import sense_columns
    >>> sense_columns(9)
    (2, 6)
    """
    if cols < 4:
        raise CondpercError(f"four_point: needs at least 4 columns, got {cols}")
    c1 = max(1, round((cols - 1) / 4))
    return c1, cols - 1 - c1


def sheet_factor(params) -> float:
    """Squares per unit conductance: G_sheet = G * sheet_factor (S/sq).

    Parameters
    ----------
    params : Params
        ``electrodes``, ``rows`` and ``cols``.

    Returns
    -------
    float
        ``(cols - 1) / rows`` for the bus bars, ``(c2 - c1) / rows`` between
        the four-point sense columns, 1 for van der Pauw (it measures R_s).

    Raises
    ------
    CondpercError
        For a four-point layout of fewer than 4 columns.

    See Also
    --------
    measure : the layout's conductance and sheet conductance.

    Examples
    --------
    >>> import condperc
    >>> from condperc.circuit import sheet_factor
    >>> sheet_factor(condperc.preset("paper", rows=10, cols=11))  # 10 squares over 10 rows
    1.0
    """
    if params.electrodes == "edges":
        return (params.cols - 1) / params.rows
    if params.electrodes == "four_point":
        c1, c2 = sense_columns(params.cols)
        return (c2 - c1) / params.rows
    return 1.0


def van_der_pauw_sheet_resistance(r1: float, r2: float) -> float:
    """R_s solving exp(-pi r1 / R_s) + exp(-pi r2 / R_s) = 1 (brentq, 1e-15 relative).

    ``r1 = r2 = R`` gives ``pi R / ln 2`` exactly (van der Pauw 1958).
    Both resistances must be positive.

    Parameters
    ----------
    r1, r2 : float
        The two four-terminal resistances (ohm), ``V_CD / I_AB`` and
        ``V_DA / I_BC``.

    Returns
    -------
    float
        The sheet resistance R_s (ohm per square).

    Raises
    ------
    CondpercError
        When a resistance is not positive and finite.

    See Also
    --------
    measure : the van der Pauw measurement of a contact history.

    Examples
    --------
    Equal resistances give ``pi R / ln 2``:

    >>> import math
    >>> from condperc.circuit import van_der_pauw_sheet_resistance
    >>> math.isclose(van_der_pauw_sheet_resistance(1.0, 1.0), math.pi / math.log(2), rel_tol=1e-14)
    True
    """
    r1, r2 = float(r1), float(r2)
    if not (r1 > 0 and r2 > 0 and math.isfinite(r1) and math.isfinite(r2)):
        raise CondpercError(f"van der Pauw: both resistances must be positive and finite, "
                            f"got {r1!r} and {r2!r}")
    big = max(r1, r2)

    def f(rs):
        return math.exp(-math.pi * r1 / rs) + math.exp(-math.pi * r2 / rs) - 1.0

    # at pi max / ln 2 the larger term is 1/2 and the other at least 1/2: f >= 0
    hi = math.pi * big / math.log(2.0)
    lo = hi
    while f(lo) >= 0.0:
        lo *= 0.5
    if f(hi) == 0.0:
        return hi
    return float(brentq(f, lo, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=200))


@dataclass(frozen=True)
class Measurement:
    """What one layout measures on the network of one etch time.

    Attributes
    ----------
    layout : str
        ``"edges"``, ``"four_point"`` or ``"van_der_pauw"``.
    conductance : float
        The layout's conductance (S): two-terminal, I / (V_c1 - V_c2), or
        1 / R_s.  0 when no current path joins the current electrodes; NaN
        when a path exists but the sense wires float or read a voltage of
        the wrong sign (a measurement that is no measurement).
    sheet_conductance : float
        S per square (module notes).
    current : float
        Current (A) through the current electrodes at the bias (for van der
        Pauw, the first configuration's).
    sense_voltages : tuple of float
        Four-point: ``(V_c1, V_c2)``; van der Pauw: ``(R1, R2)`` in ohm; the
        bus bars: ``()``.

    See Also
    --------
    measure : makes one.
    sheet_factor : from conductance to sheet conductance.

    Examples
    --------
    >>> import condperc
    >>> from condperc.circuit import measure
    >>> hist = condperc.ContactHistory(1, 3, condperc.Contacts([0, 1], [1, 2], [1.0, 2.0]))
    >>> p = condperc.preset("paper", rows=1, cols=3, electrode_resistance=0.0,
    ...                     wire_resistance=False)
    >>> m = measure(hist, 2.0, p)  # two 100-ohm contacts in series
    >>> m.layout, m.conductance, m.sheet_conductance
    ('edges', 0.005, 0.01)
    """

    layout: str
    conductance: float
    sheet_conductance: float
    current: float
    sense_voltages: tuple[float, ...] = ()


def _column_mean(potentials, node_of_wire, rows, cols, c) -> float:
    phi = np.asarray(potentials)[node_of_wire[np.arange(rows) * cols + c]]
    phi = phi[np.isfinite(phi)]
    return float(phi.mean()) if phi.size else math.nan


def _corner_network(history, t, params, resistances, wires_in, wires_out):
    """Contacts present at t; current in through the wires ``wires_in``, out through ``wires_out``.

    Each wire of a corner contact is joined to its electrode node through
    ``electrode_resistance`` plus, with wire resistance, its exposed length
    (the contact touches it where it leaves the template); a wire whose
    link is 0 is merged into the electrode node.  Returns the network and
    the node that carries each wire's potential.
    """
    n = history.n_wires
    source, sink = n, n + 1
    m = history.contacts.count_at(t)
    r_wire = _wire_resistance(history, params, t) if params.wire_resistance else np.zeros(n)
    node_of_wire = np.arange(n, dtype=np.int64)
    link_edges, link_g = [], []
    for wires, node in ((wires_in, source), (wires_out, sink)):
        r = float(params.electrode_resistance) + r_wire[wires]
        node_of_wire[wires[r == 0]] = node
        link_edges.append(np.column_stack((wires[r > 0], np.full(np.count_nonzero(r > 0),
                                                                 node))))
        link_g.append(1.0 / r[r > 0])
    node_map = np.concatenate((node_of_wire, [source, sink]))
    e = node_map[np.column_stack((history.contacts.i[:m], history.contacts.j[:m]))]
    g = 1.0 / np.asarray(resistances[:m], dtype=np.float64)
    if params.tunnelling:
        found = tunnel_pairs(history, t, params)
        pairs, g_tunnel = found.pairs, found.conductance
        e = np.concatenate((e, node_map[pairs] if pairs.size else np.empty((0, 2), np.int64)))
        g = np.concatenate((g, g_tunnel))
    live = e[:, 0] != e[:, 1]
    wire = np.full((n + 2, 2), -1, dtype=np.int64)
    wire[:n, 0], wire[:n, 1] = np.divmod(np.arange(n), history.cols)
    net = ResistorNetwork(n + 2, np.concatenate([e[live], *link_edges]).astype(np.int64),
                          np.concatenate([g[live], *link_g]), source, sink, wire=wire,
                          node_of_wire=node_of_wire)
    return net


def _check_history(history) -> None:
    if not isinstance(history, ContactHistory):
        raise CondpercError("history: expected a condperc ContactHistory")
    if history.boundary == "periodic":
        raise CondpercError("history: a periodic array has no edges or corners for the "
                            "electrodes; use a rigid or free boundary")


def corner_blocks(rows: int, cols: int, size: int = 1) -> tuple[np.ndarray, ...]:
    """Wires of the van der Pauw contacts A, B, C, D: ``size x size`` blocks at the corners.

    Clockwise from the origin: A at (0, 0), B at (0, cols-1), C at
    (rows-1, cols-1), D at (rows-1, 0).  Needs ``2 size <= min(rows, cols)``.

    Parameters
    ----------
    rows, cols : int
        Shape of the array.
    size : int
        Side of each corner block, in wires.

    Returns
    -------
    tuple of 4 ndarray of int64
        The wire indices ``r * cols + c`` of blocks A, B, C and D.

    Raises
    ------
    CondpercError
        When the four blocks do not fit: ``2 size > min(rows, cols)``.

    See Also
    --------
    measure : the van der Pauw measurement through these contacts.

    Examples
    --------
    >>> from condperc.circuit import corner_blocks
    >>> [b.tolist() for b in corner_blocks(4, 4)]
    [[0], [3], [15], [12]]
    """
    if 2 * size > min(rows, cols):
        raise CondpercError(f"corner_contact_size: {size} x {size} corner contacts need at "
                            f"least {2 * size} rows and columns, got {rows} x {cols}")
    r = np.arange(size)
    lo_r, hi_r, lo_c, hi_c = r, rows - 1 - r, r, cols - 1 - r

    def block(rs, cs):
        return np.sort((rs[:, None] * cols + cs[None, :]).ravel())

    return block(lo_r, lo_c), block(lo_r, hi_c), block(hi_r, hi_c), block(hi_r, lo_c)


def _block_mean(potentials, net, wires) -> float:
    phi = np.asarray(potentials)[net.node_of_wire[wires]]
    phi = phi[np.isfinite(phi)]
    return float(phi.mean()) if phi.size else math.nan


def measure(history, t: float, params=None, *, resistances=None, rng=None,
            backend: str = "kirchhoff", options=None, method: str | None = None) -> Measurement:
    """Measure the network of etch time ``t`` with ``params.electrodes``.

    Parameters
    ----------
    history : ContactHistory
    t : float
        Etch time.
    params : Params, optional
        Default ``history.params`` or the paper preset.
    resistances : ndarray, optional
        Every contact's resistance (:func:`contact_resistances`).
    rng : seed of the contact-resistance draws when ``resistances`` is not given.
    backend, options, method
        As for :func:`solve`.

    Returns
    -------
    Measurement

    Notes
    -----
    The bus-bar and four-point layouts solve one network, van der Pauw two
    (current A -> B, then B -> C).  A van der Pauw measurement does not
    depend on ``electrode_resistance`` at all (point contacts: the current
    enters at one node whatever the lead resistance); a four-point
    measurement does not where every column is an equipotential (e.g. a
    uniform lattice), and elsewhere only through the way the bus bars'
    resistances share the current among the edge wires.

    Raises
    ------
    CondpercError
        For a periodic history, or a layout that does not fit the array (too
        few columns for the sense lines, corner blocks too large).

    See Also
    --------
    Measurement : what it returns.
    layout_decks : the same measurement as SPICE decks.
    conductance_history : the layout's conductance over the etch.

    Examples
    --------
    >>> import condperc
    >>> from condperc.circuit import measure
    >>> hist = condperc.ContactHistory(1, 3, condperc.Contacts([0, 1], [1, 2], [1.0, 2.0]))
    >>> p = condperc.preset("paper", rows=1, cols=3, electrode_resistance=0.0,
    ...                     wire_resistance=False)
    >>> measure(hist, 1.5, p).conductance  # only 0-1 has formed: no path
    0.0
    """
    params = _default_params(history, params)
    _check_history(history)
    if resistances is None:
        resistances = contact_resistances(history, params, rng=rng)
    bias = float(params.bias_voltage)
    rows, cols = history.rows, history.cols
    layout = params.electrodes
    if layout in ("edges", "four_point"):
        net = build_network(history, t, params, resistances=resistances)
        sol = solve(net, backend=backend, bias_voltage=bias, options=options, method=method)
        if layout == "edges":
            g = sol.conductance
            return Measurement(layout, g, g * sheet_factor(params), sol.current)
        c1, c2 = sense_columns(cols)
        v1 = _column_mean(sol.potentials, net.node_of_wire, rows, cols, c1)
        v2 = _column_mean(sol.potentials, net.node_of_wire, rows, cols, c2)
        if sol.current == 0:
            g = 0.0
        elif math.isfinite(v1 - v2) and (v1 - v2) * bias > 0:
            g = sol.current / (v1 - v2)
        else:
            g = math.nan
        return Measurement(layout, g, g * sheet_factor(params), sol.current, (v1, v2))
    if layout != "van_der_pauw":
        raise CondpercError(f"electrodes: must be one of {', '.join(LAYOUTS)}, got {layout!r}")
    a, b, c, d = corner_blocks(rows, cols, params.corner_contact_size)
    net1 = _corner_network(history, t, params, resistances, a, b)
    net2 = _corner_network(history, t, params, resistances, b, c)
    first = solve(net1, backend=backend, bias_voltage=bias, options=options, method=method)
    second = solve(net2, backend=backend, bias_voltage=bias, options=options, method=method)
    if first.current == 0 or second.current == 0:
        return Measurement(layout, 0.0, 0.0, first.current, (math.inf, math.inf))
    # the probes are ideal voltmeters: the mean potential of their wires
    r1 = (_block_mean(first.potentials, net1, d)
          - _block_mean(first.potentials, net1, c)) / first.current
    r2 = (_block_mean(second.potentials, net2, a)
          - _block_mean(second.potentials, net2, d)) / second.current
    if r1 > 0 and r2 > 0 and math.isfinite(r1) and math.isfinite(r2):
        g = 1.0 / van_der_pauw_sheet_resistance(r1, r2)
    else:
        g = math.nan
    return Measurement(layout, g, g, first.current, (float(r1), float(r2)))


def layout_decks(history, t: float, params=None, *, resistances=None, rng=None,
                 bias_voltage: float | None = None, title: str | None = None, bias=_UNSET
                 ) -> list[tuple[str, str]]:
    """SPICE ``.op`` decks that measure the network of time ``t`` as ``params.electrodes`` does.

    Returns ``[(suffix, text), ...]``: one deck for the bus bars and for
    four-point (the latter with two sense nodes, each joined to every wire
    of its column through :data:`SENSE_RESISTANCE`), two for van der Pauw
    (suffixes ``"_AB"``: current A -> B, and ``"_BC"``: current B -> C; the
    probes are the corner wires themselves).  Comments name the sense nodes
    and say how the layout's conductance follows from their voltages.

    Parameters
    ----------
    history : ContactHistory
    t : float
        Etch time.
    params : Params, optional
        Default ``history.params`` or the paper preset; ``electrodes`` picks
        the layout.
    resistances : ndarray, optional
        Every contact's resistance (:func:`contact_resistances`).
    rng : int or numpy.random.Generator, optional
        Seed of the contact-resistance draws when ``resistances`` is not given.
    bias_voltage : float, optional
        Default ``params.bias_voltage``.
    title : str, optional
        Title line of each deck.
    bias : float, optional
        Deprecated name of ``bias_voltage``.

    Returns
    -------
    list of (str, str)
        ``(suffix, deck text)`` of each deck.

    Raises
    ------
    CondpercError
        For a periodic history, or a layout that does not fit the array.

    See Also
    --------
    measure : the same measurement by the Kirchhoff solver.
    write_netlist : one ``.op`` deck of a network.

    Examples
    --------
    >>> import condperc
    >>> from condperc.circuit import layout_decks
    >>> hist = condperc.ContactHistory(1, 3, condperc.Contacts([0, 1], [1, 2], [1.0, 2.0]))
    >>> p = condperc.preset("paper", rows=1, cols=3, electrode_resistance=0.0,
    ...                     wire_resistance=False)
    >>> [(suffix, text.splitlines()[0]) for suffix, text in layout_decks(hist, 2.0, p)]
    [('', 'condperc: 1 x 3 array at etch time t = 2.0')]
    """
    params = _default_params(history, params)
    _check_history(history)
    if resistances is None:
        resistances = contact_resistances(history, params, rng=rng)
    if bias is not _UNSET:
        warn_deprecated("layout_decks(bias=...)", "bias_voltage=...")
        bias_voltage = bias
    v = bias_voltage_of(bias_voltage, params)
    rows, cols = history.rows, history.cols
    head = title or f"condperc: {rows} x {cols} array at etch time t = {t!r}"
    layout = params.electrodes
    if layout in ("edges", "four_point"):
        net = build_network(history, t, params, resistances=resistances)
        if layout == "edges":
            return [("", deck_text(net, bias=v, title=head))]
        c1, c2 = sense_columns(cols)
        n0 = net.n_nodes
        wires = [net.node_of_wire[np.arange(rows) * cols + c] for c in (c1, c2)]
        extra_edges = np.concatenate([np.column_stack((w, np.full(rows, n0 + k)))
                                      for k, w in enumerate(wires)])
        wire = np.concatenate((net.wire, np.full((2, 2), -1, dtype=np.int64)))
        sensed = dataclasses.replace(
            net, n_nodes=n0 + 2, edges=np.concatenate((net.edges, extra_edges)),
            conductance=np.concatenate((net.conductance,
                                        np.full(2 * rows, 1.0 / SENSE_RESISTANCE))),
            wire=wire)
        names = _node_names(sensed)
        s1, s2 = names[n0], names[n0 + 1]
        notes = (f"* four-point: sense lines {s1} (column {c1}) and {s2} (column {c2}), "
                 f"each joined to every wire of its column through {SENSE_RESISTANCE:g} ohm",
                 f"* G_4p = i_delivered / (v({s1}) - v({s2})); G_sheet = G_4p * "
                 f"{c2 - c1} / {rows} S/sq")
        return [("", deck_text(sensed, bias=v, title=head + " (four-point)", extra=notes))]
    blocks = corner_blocks(rows, cols, params.corner_contact_size)
    a, b, c, d = blocks
    decks = []
    for suffix, (i_in, i_out), probes in (("_AB", (a, b), (d, c)), ("_BC", (b, c), (a, d))):
        net = _corner_network(history, t, params, resistances, i_in, i_out)
        n0 = net.n_nodes
        if params.corner_contact_size > 1:
            # each probe a sense node joined to every wire of its block
            extra = np.concatenate([np.column_stack((net.node_of_wire[w], np.full(w.size, n0 + k)))
                                    for k, w in enumerate(probes)])
            net = dataclasses.replace(
                net, n_nodes=n0 + 2, edges=np.concatenate((net.edges, extra)),
                conductance=np.concatenate((net.conductance,
                                            np.full(extra.shape[0], 1.0 / SENSE_RESISTANCE))),
                wire=np.concatenate((net.wire, np.full((2, 2), -1, dtype=np.int64))))
            names = _node_names(net)
            p_name, q_name = names[n0], names[n0 + 1]
        else:
            names = _node_names(net)
            p_name, q_name = (names[int(net.node_of_wire[w[0]])] for w in probes)
        which = "R1 = R_AB,CD" if suffix == "_AB" else "R2 = R_BC,DA"
        notes = (f"* van der Pauw: current {suffix[1]} -> {suffix[2]}, probes {p_name} and "
                 f"{q_name} ({params.corner_contact_size} x {params.corner_contact_size} "
                 "corner contacts)",
                 f"* {which} = (v({p_name}) - v({q_name})) / i_delivered; R_s from "
                 "exp(-pi R1/R_s) + exp(-pi R2/R_s) = 1")
        decks.append((suffix, deck_text(net, bias=v, title=f"{head} (van der Pauw, "
                                        f"{suffix[1:]})", extra=notes)))
    return decks
