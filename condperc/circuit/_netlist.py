"""SPICE netlists: writing decks of resistor networks and etches, and a safe reader.

condperc writes plain SPICE that ngspice, Xyce and LTspice read: a title
line, comments mapping each node to its wire, one DC voltage source between
the electrodes, one resistor per branch, ``.op`` (or ``.tran``) and
``.end``.  :func:`read_netlist` accepts what condperc writes and typical
hand-made resistor decks, and refuses everything else with an error naming
the line: a deck that condperc reads is parsed, never handed to a simulator
verbatim.
"""

from __future__ import annotations

import math
import os
import re
import stat
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .._deprecation import warn_deprecated
from .._errors import CondpercError, NetlistError
from .._history import ContactHistory
from .._io import atomic_write_text
from .._version import __version__
from ._deckscan import DeckScan, scan_deck
from ._network import (
    ResistorNetwork,
    _default_params,
    _wire_resistance,
    build_network,
    contact_resistances,
)
from ._options import bias_voltage_of

__all__ = [
    "Netlist",
    "deck_text",
    "parse_netlist",
    "parse_value",
    "read_netlist",
    "transient_deck_text",
    "write_netlist",
    "write_transient_netlist",
]

#: Largest deck :func:`read_netlist` reads (bytes); a deck of 10^6 resistors is about 30 MB.
MAX_DECK_BYTES = 1 << 30

_UNSET = object()

#: Resistance of an open switch in transient decks (ohm).
SWITCH_OFF_RESISTANCE = 1e15

_SUFFIX = {"f": 1e-15, "p": 1e-12, "n": 1e-9, "u": 1e-6, "m": 1e-3, "k": 1e3,
           "meg": 1e6, "g": 1e9, "t": 1e12}
_VALUE = re.compile(r"^([+-]?(?:\d+\.?\d*|\.\d+)(?:e[+-]?\d+)?)(meg|[fpnumkgt])?([a-z]*)$")
_NODE = re.compile(r"^[a-z0-9_.:#\[\]+-]+$")
_GROUND = ("0", "gnd")
_PLAIN_START = frozenset("0123456789.+-")


def _fmt(x: float) -> str:
    """Shortest text that reads back as the same double."""
    return repr(float(x))


# -- writing ---------------------------------------------------------------

def _node_names(net: ResistorNetwork) -> list[str]:
    names = [f"n{k}" for k in range(net.n_nodes)]
    names[net.sink] = "0"
    return names


def _describe_node(net: ResistorNetwork, k: int) -> str:
    if k == net.source:
        return "source electrode (touches column 0)" if net.wire is not None else "source"
    if k == net.sink:
        return "sink electrode, ground" if net.wire is not None else "sink, ground"
    if net.wire is not None and net.wire[k, 0] >= 0:
        return f"wire (row {net.wire[k, 0]}, col {net.wire[k, 1]})"
    return f"node {k}"


def _live_nodes(net: ResistorNetwork) -> np.ndarray:
    """Mask of nodes in the electrodes' components (islands dropped)."""
    n = net.n_nodes
    u, v = net.edges[:, 0], net.edges[:, 1]
    adj = sp.coo_matrix((np.ones(u.size), (u, v)), shape=(n, n))
    _, lab = connected_components(adj, directed=False)
    return (lab == lab[net.source]) | (lab == lab[net.sink])


def deck_text(net: ResistorNetwork, *, bias: float = 1.0, title: str | None = None,
              comments: bool = True, analysis: str = "op",
              extra: tuple[str, ...] = ()) -> str:
    """The SPICE text of ``net`` under a DC bias (see :func:`write_netlist`)."""
    names = _node_names(net)
    live = _live_nodes(net)
    lines = [title or f"condperc {__version__}: resistor network, {net.n_resistors} resistors"]
    if comments:
        lines.append("* written by condperc; node 0 is the sink electrode (ground)")
        lines.append(f"* Vbias drives the source electrode {names[net.source]} at {_fmt(bias)} V;"
                     " i(vbias) = -current delivered")
        dropped = int(np.count_nonzero(~live))
        if dropped:
            lines.append(f"* {dropped} nodes joined to neither electrode are left out"
                         " (they carry no current)")
        for k in np.flatnonzero(live):
            lines.append(f"* {names[k]} = {_describe_node(net, int(k))}")
    lines.append(f"Vbias {names[net.source]} 0 DC {_fmt(bias)}")
    keep = live[net.edges[:, 0]]
    width = len(str(net.n_resistors))
    for e in np.flatnonzero(keep):
        a, b = net.edges[e]
        lines.append(f"R{e + 1:0{width}d} {names[a]} {names[b]} {_fmt(1.0 / net.conductance[e])}")
    lines.extend(extra)
    lines.append(f".{analysis}")
    lines.append(".end")
    return "\n".join(lines) + "\n"


def write_netlist(net, path: str | os.PathLike, analysis: str = "op", *,
                  bias_voltage: float | None = None, title: str | None = None,
                  params=None, times=None, bias=_UNSET) -> Path:
    """Write a SPICE deck of a resistor network (atomically).

    Parameters
    ----------
    net : ResistorNetwork, or ContactHistory for ``analysis="tran"``
        The network; for a transient deck, the contact history of the etch
        (see :func:`write_transient_netlist`).
    path : path-like
        Output file (written through a temporary file and a rename).
    analysis : {"op", "tran"}
        ``"op"``: a DC operating point.  ``"tran"``: one transient run over
        the whole etch, each contact a switch closing at its formation time.
    bias_voltage : float, optional
        Voltage of the source between the electrodes (default
        ``Params.bias_voltage``, 0.1 V, for a network; ``params.bias_voltage``
        for an etch).
    title : str, optional
        Title line of the deck.
    params, times
        For ``analysis="tran"`` only; see :func:`write_transient_netlist`.
    bias : float, optional
        Deprecated name of ``bias_voltage``.

    Returns
    -------
    pathlib.Path

    Notes
    -----
    Node ``0`` is the sink electrode; network node ``k`` is ``nk``, and a
    comment maps every node to its wire ``(row, col)``.  Nodes joined to
    neither electrode carry no current and would leave a simulator's matrix
    singular; they are left out (and counted in a comment).  Resistances
    are written with 17 significant digits, so the deck reads back to the
    same network.

    Raises
    ------
    CondpercError
        For an unknown analysis, a network that is not a ResistorNetwork (or,
        for ``"tran"``, not a ContactHistory), or a zero or non-finite bias.
    OutputFileError
        When the file cannot be written.

    See Also
    --------
    read_netlist : reads it back to the same network.
    write_transient_netlist : one deck for a whole etch.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from condperc.circuit import ResistorNetwork, write_netlist
    >>> path = write_netlist(ResistorNetwork.from_edges([(0, 1)], 0.01, 0, 1),
    ...                      pathlib.Path(tempfile.mkdtemp()) / "one.cir")
    >>> [line for line in path.read_text().splitlines() if not line.startswith("*")][1:]
    ['Vbias n0 0 DC 0.1', 'R1 n0 0 100.0', '.op', '.end']
    """
    if bias is not _UNSET:
        warn_deprecated("write_netlist(bias=...)", "bias_voltage=...")
        bias_voltage = bias
    if analysis == "tran":
        if not isinstance(net, ContactHistory):
            raise CondpercError("write_netlist: analysis 'tran' needs the contact history "
                                "of the etch (or use write_transient_netlist)")
        return write_transient_netlist(net, path, params, times=times, bias_voltage=bias_voltage,
                                       title=title)
    if analysis != "op":
        raise CondpercError(f"analysis: must be 'op' or 'tran', got {analysis!r}")
    if not isinstance(net, ResistorNetwork):
        raise CondpercError("write_netlist: expected a ResistorNetwork")
    v = bias_voltage_of(bias_voltage)
    path = Path(path)
    atomic_write_text(path, deck_text(net, bias=v, title=title))
    return path


def _switch_thresholds(t_on: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Control thresholds that close each switch strictly before its t_on.

    A threshold ``t_on - delta`` with ``delta`` below half the smallest gap
    between distinct contact and snapshot times closes a contact before any
    snapshot at or after ``t_on`` and after every snapshot before it.
    """
    marks = np.unique(np.concatenate((t_on, times)))
    gaps = np.diff(marks)
    gaps = gaps[gaps > 0]
    delta = 0.25 * (gaps.min() if gaps.size else 1.0)
    return t_on - delta


#: Floor (ohm) of an edge wire's link resistance in a transient deck, where
#: electrode_resistance is 0 and the exposed length still 0 at the start.
MIN_LINK_RESISTANCE = 1e-9


def transient_deck_text(history: ContactHistory, params=None, *, times=None,
                        bias: float | None = None, title: str | None = None,
                        rng=None) -> tuple[str, np.ndarray, float]:
    """Text of the transient deck of an etch; also the snapshot times and the time offset.

    See :func:`write_transient_netlist`.  Returns ``(text, times, offset)``:
    etch time ``t`` is simulation time ``t + offset`` (seconds), ``offset``
    making every time positive.
    """
    params = _default_params(history, params)
    if params.tunnelling:
        raise CondpercError("transient decks do not model tunnelling (its gaps change with "
                            "every snapshot); write .op decks per time")
    if times is None:
        times = history.times if history.times.size else np.unique(history.contacts.t_on)
    times = np.unique(np.asarray(times, dtype=np.float64).ravel())
    if times.size == 0 or not np.all(np.isfinite(times)):
        raise CondpercError("times: need at least one finite snapshot time")
    v = float(params.bias_voltage if bias is None else bias)
    # the permanent part: the electrode resistors of a network without contacts
    resist = contact_resistances(history, params, rng=rng)
    t_before = float(history.contacts.t_on[0]) - 1.0 if len(history.contacts) else 0.0
    wire_slope = None
    if params.wire_resistance:
        # the edge wires' resistance grows with the exposed length, v0 t s_k:
        # resistance = electrode_resistance + slope_k * t, written as a
        # behavioural source whose resistance follows the clock (time)
        wire_slope = _wire_resistance(history, params, 1.0)
        if not np.allclose(_wire_resistance(history, params, 2.0), 2.0 * wire_slope,
                           rtol=1e-12, atol=0):
            raise CondpercError("transient decks need exposed lengths proportional to the "
                                "etch time; write .op decks per time")
        # a positive electrode resistance keeps every edge wire its own node
        r_el = params.electrode_resistance
        links = params.replace(wire_resistance=False, electrode_resistance=r_el or 1.0)
        net0 = build_network(history, t_before, links, resistances=resist)
    else:
        net0 = build_network(history, t_before, params, resistances=resist)
    names = _node_names(net0)
    c = history.contacts
    node_of = np.concatenate((net0.node_of_wire, [net0.source, net0.sink]))
    ci, cj = node_of[c.i], node_of[c.j]
    live = ci != cj
    t_lo = min(float(times[0]), float(c.t_on[0]) if len(c) else float(times[0]))
    offset = 1.0 - t_lo
    thr = _switch_thresholds(c.t_on, times) + offset
    t_stop = float(times[-1]) + offset
    lines = [title or f"condperc {__version__}: transient etch of a "
             f"{history.rows} x {history.cols} array"]
    lines.append("* written by condperc; node 0 is the sink electrode (ground)")
    lines.append(f"* simulation time (s) = etch time + {_fmt(offset)}; I(t) = -i(vbias)")
    lines.append("* each contact is a switch closed by the clock vclk = time before its t_on")
    used = np.zeros(net0.n_nodes, dtype=bool)
    used[net0.edges.ravel()] = True
    used[ci[live]] = used[cj[live]] = True
    used[[net0.source, net0.sink]] = True
    for k in np.flatnonzero(used):
        lines.append(f"* {names[k]} = {_describe_node(net0, int(k))}")
    lines.append(f"Vbias {names[net0.source]} 0 DC {_fmt(v)}")
    corners = " ".join(f"{_fmt(x)} {_fmt(x)}" for x in
                       np.unique(np.concatenate(([0.0], times + offset))))
    lines.append(f"Vclk clk 0 PWL({corners})")
    width = len(str(max(net0.n_resistors, len(c))))
    if wire_slope is not None:
        lines.append(f"* edge wire links: electrode_resistance + slope * (v(clk) - "
                     f"{_fmt(offset)}), the wire's resistance growing with its exposed length")
    for e in range(net0.n_resistors):
        a, b = net0.edges[e]
        if wire_slope is None or min(a, b) >= history.n_wires:
            lines.append(f"R{e + 1:0{width}d} {names[a]} {names[b]} "
                         f"{_fmt(1.0 / net0.conductance[e])}")
            continue
        wire = a if a < history.n_wires else b
        r_of_t = (f"max({_fmt(params.electrode_resistance)} + {_fmt(wire_slope[wire])} * "
                  f"(v(clk) - {_fmt(offset)}), {_fmt(MIN_LINK_RESISTANCE)})")
        lines.append(f"B{e + 1:0{width}d} {names[a]} {names[b]} "
                     f"i = v({names[a]}, {names[b]}) / {r_of_t}")
    for q in np.flatnonzero(live):
        lines.append(f"S{q + 1:0{width}d} {names[ci[q]]} {names[cj[q]]} clk 0 sw{q + 1}"
                     f" ; t_on = {_fmt(c.t_on[q])}")
        lines.append(f".model sw{q + 1} sw(vt={_fmt(thr[q])} vh=0 ron={_fmt(resist[q])} "
                     f"roff={_fmt(SWITCH_OFF_RESISTANCE)})")
    dt = max((t_stop - offset - t_lo) / 1000.0, 1e-9)
    lines.append(f".tran {_fmt(dt)} {_fmt(t_stop)}")
    # what `ngspice -b deck.cir` prints: the clock (simulation time) and the source current
    lines.append(".print tran v(clk) i(vbias)")
    lines.append(".end")
    return "\n".join(lines) + "\n", times, offset


def write_transient_netlist(history: ContactHistory, path: str | os.PathLike, params=None,
                            times=None, *, bias_voltage: float | None = None,
                            title: str | None = None, rng=None, bias=_UNSET) -> Path:
    """Write one transient SPICE deck covering a whole etch (atomically).

    Parameters
    ----------
    history : ContactHistory
        The etch.
    path : path-like
        Output file.
    params : Params, optional
        Electrical parameters (default ``history.params`` or the paper
        preset).  With ``wire_resistance`` each edge wire's link to its
        electrode is a behavioural current source (ngspice ``B``) whose
        resistance grows with the clock, ``electrode_resistance + rho v0
        s_k t / (pi R^2)``; the exposed lengths must be proportional to
        the etch time.
    times : array_like, optional
        Snapshot times at which I(t) is to be read (default
        ``history.times``, or every contact time).  The clock's PWL corners
        sit at these times, so the simulator computes a time point exactly
        there.
    bias_voltage : float, optional
        Bias voltage (default ``params.bias_voltage``).  ``bias`` is its
        deprecated name.
    rng : int or numpy.random.Generator, optional
        Seed of the contact-resistance draws (as in
        :func:`~condperc.circuit.build_network`).

    Returns
    -------
    pathlib.Path

    Notes
    -----
    Simulation time is etch time plus an offset that makes it positive. A
    clock source ``vclk`` equals the simulation time; contact ``q`` is a
    voltage-controlled switch (ngspice ``sw`` model, ``ron`` its contact
    resistance, ``roff`` = :data:`SWITCH_OFF_RESISTANCE`, no hysteresis)
    whose threshold lies a little before ``t_on`` (see
    :func:`_switch_thresholds`), so at every snapshot time exactly the
    contacts with ``t_on <= t`` are closed.  The network is purely
    resistive, so the transient at a snapshot time is the DC operating
    point of the network of that time: ``I(t) = bias * G(t)``, up to the
    leakage ``bias / roff`` of each open switch.  A ``.print tran v(clk)
    i(vbias)`` line makes ``ngspice -b deck.cir`` print the clock and the
    source current at every time point (``I(t) = -i(vbias)``).

    Raises
    ------
    CondpercError
        For tunnelling (its gaps change with every snapshot), exposed lengths
        not proportional to the etch time, or no finite snapshot time.
    OutputFileError
        When the file cannot be written.

    See Also
    --------
    ngspice_transient : runs such a deck and returns I(t).
    conductance_history : the same curve from the Kirchhoff solver.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import condperc
    >>> from condperc.circuit import write_transient_netlist
    >>> hist = condperc.ContactHistory(1, 3, condperc.Contacts([0, 1], [1, 2], [1.0, 2.0]))
    >>> p = condperc.preset("paper", rows=1, cols=3, wire_resistance=False)
    >>> path = write_transient_netlist(hist, pathlib.Path(tempfile.mkdtemp()) / "etch.cir", p,
    ...                                times=[1.0, 2.0])
    >>> ".tran" in path.read_text()
    True
    """
    if bias is not _UNSET:
        warn_deprecated("write_transient_netlist(bias=...)", "bias_voltage=...")
        bias_voltage = bias
    text, _, _ = transient_deck_text(history, params, times=times, bias=bias_voltage, title=title,
                                     rng=rng)
    path = Path(path)
    atomic_write_text(path, text)
    return path


# -- reading ---------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Netlist:
    """A parsed resistor deck.

    Attributes
    ----------
    network : ResistorNetwork
        The resistors, ``source``/``sink`` the + and - nodes of the
        voltage source.
    title : str
        The deck's title line.
    voltage : float
        DC value of the voltage source (V).
    source_name : str
        Name of the voltage source.
    node_names : tuple of str
        Name of each network node, lower case as SPICE reads them.
    resistor_names : tuple of str
        Name of each resistor, in network order.
    current_sources : tuple of (str, int, int, float)
        DC current sources: name, + node, - node, value (A); positive
        current flows from the + node through the source to the - node.
    ground : int or None
        Node index of ground (``0`` or ``gnd``), if the deck uses it.

    See Also
    --------
    read_netlist : makes one from a file.
    solve_netlist : its conductance and source current.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from condperc.circuit import ResistorNetwork, read_netlist, write_netlist
    >>> path = write_netlist(ResistorNetwork.from_edges([(0, 1)], 0.01, 0, 1),
    ...                      pathlib.Path(tempfile.mkdtemp()) / "one.cir")
    >>> nl = read_netlist(path)
    >>> nl.source_name, nl.voltage, nl.resistor_names
    ('Vbias', 0.1, ('R1',))
    """

    network: ResistorNetwork
    title: str
    voltage: float
    source_name: str
    node_names: tuple[str, ...]
    resistor_names: tuple[str, ...]
    current_sources: tuple[tuple[str, int, int, float], ...] = ()
    ground: int | None = None


def parse_value(token: str, where: str = "value") -> float:
    """A SPICE number: ``1.5k``, ``2meg``, ``10u``, ``3.3e-3``, ``100ohm``...

    Suffixes (case-insensitive): f p n u m k meg g t; letters after them are
    ignored as SPICE does (``10kOhm`` is 1e4).  Raises
    :class:`NetlistError` naming ``where``.
    """
    if token[:1] in _PLAIN_START and "_" not in token:
        try:  # plain numbers, the common case, without the regular expression
            x = float(token)
        except ValueError:
            pass
        else:
            if math.isfinite(x):
                return x
    m = _VALUE.match(token.lower())
    if not m:
        raise NetlistError(f"{where}: {token!r} is not a SPICE number")
    return float(m.group(1)) * _SUFFIX.get(m.group(2) or "", 1.0)


def _logical_lines(text: str) -> list[list]:
    """[line number, text] of each logical line after the title; '+' joins lines."""
    out: list[list] = []
    for no, raw in enumerate(text.splitlines()[1:], start=2):
        line = raw.strip()
        if not line:
            continue
        first = line[0]
        if first == "*":
            continue
        if first == "+":
            if not out:
                raise NetlistError(f"line {no}: continuation '+' with nothing to continue")
            out[-1][1] += " " + line[1:]
            continue
        out.append([no, line])
    for item in out:
        line = item[1]
        if ";" in line or "$" in line:
            for mark in (";", " $ ", "\t$ "):
                cut = line.find(mark)
                if cut >= 0:
                    line = line[:cut]
            item[1] = line.strip()
    return out


def _resistances(tokens: list[str], names: list[str], lines: list[int]) -> np.ndarray:
    """Resistance values of all resistors, checked positive and finite.

    Plain numbers are converted in one pass; a deck with SPICE suffixes
    falls back to :func:`parse_value` token by token.
    """
    values = None
    if not any("_" in t for t in tokens):
        try:  # float() per token is far faster than NumPy's string conversion
            values = np.array([float(t) for t in tokens], dtype=np.float64)
        except ValueError:
            values = None
    if values is None:
        values = np.array([parse_value(t, f"line {no}: {n}")
                           for t, n, no in zip(tokens, names, lines, strict=True)],
                          dtype=np.float64)
    bad = np.flatnonzero(~(np.isfinite(values) & (values > 0)))
    if bad.size:
        q = int(bad[0])
        raise NetlistError(f"line {lines[q]}: {names[q]}: resistance must be positive "
                           f"and finite, got {tokens[q]}")
    return values


def _from_scan(scan: DeckScan) -> Netlist | None:
    """The Netlist of a scanned deck, or None when a value or source needs the line reader."""
    try:
        distinct = np.array([parse_value(t) for t in scan.value_tokens], dtype=np.float64)
    except NetlistError:
        return None
    if not np.all(np.isfinite(distinct) & (distinct > 0)):
        return None
    vsrc = None
    isrc = []
    for kind, name, a, b, words in scan.sources:
        rest = words[3:]
        if rest and rest[0].lower() == "dc":
            rest = rest[1:]
        if len(rest) != 1:
            return None
        try:
            value = parse_value(rest[0])
        except NetlistError:
            return None
        if not math.isfinite(value):
            return None
        if kind == "v":
            if vsrc is not None or a == b or value == 0:
                return None
            vsrc = (name, a, b, value)
        else:
            isrc.append((name, a, b, value))
    if vsrc is None:
        return None
    vname, p, m, v = vsrc
    net = ResistorNetwork(max(len(scan.node_names), 2), scan.edges,
                          1.0 / distinct[scan.value_index], p, m)
    return Netlist(net, scan.title, v, vname, tuple(scan.node_names),
                   tuple(scan.resistor_names), tuple(isrc), scan.ground)


def parse_netlist(text: str, name: str = "netlist") -> Netlist:
    """Parse deck text; see :func:`read_netlist`."""
    if "\x00" in text:
        raise NetlistError(f"{name}: not a text file")
    # a plain deck (what condperc writes) in one vectorised pass; anything else,
    # including every deck with an error, line by line
    scan = scan_deck(text)
    if scan is not None:
        nl = _from_scan(scan)
        if nl is not None:
            return nl
    return _parse_lines(text, name)


def _parse_lines(text: str, name: str) -> Netlist:
    """Parse deck text line by line, naming the line of any error."""
    lines = text.splitlines()
    if not lines:
        raise NetlistError(f"{name}: empty deck")
    title = lines[0].strip()
    node_index: dict[str, int] = {}
    seen: dict[str, int] = {}
    r_u: list[int] = []
    r_v: list[int] = []
    r_val: list[str] = []
    r_names: list[str] = []
    r_line: list[int] = []
    vsrc: list[tuple] = []
    isrc: list[tuple] = []
    ended = False

    def node(tok: str, no: int) -> int:
        t = tok.lower()
        k = node_index.get(t)
        if k is not None:
            return k
        if not _NODE.match(t):
            raise NetlistError(f"line {no}: {tok!r} is not a valid node name")
        if t == "gnd":
            t = "0"
        if t not in node_index:
            node_index[t] = len(node_index)
        return node_index[t]

    get = node_index.get
    for no, line in _logical_lines(text):
        if ended:
            break
        if not line:
            continue
        if "`" in line or line.startswith("!"):
            raise NetlistError(f"line {no}: shell commands are refused")
        tokens = line.split()
        head = tokens[0].lower()
        if head[0] == "r" and len(tokens) == 4 and head not in seen:  # the common line
            seen[head] = no
            a = get(tokens[1].lower())
            b = get(tokens[2].lower())
            r_u.append(node(tokens[1], no) if a is None else a)
            r_v.append(node(tokens[2], no) if b is None else b)
            r_val.append(tokens[3])
            r_names.append(tokens[0])
            r_line.append(no)
            continue
        if head.startswith("."):
            if head == ".end":
                ended = True
                continue
            if head == ".op" and len(tokens) == 1:
                continue
            if head in (".control", ".endc"):
                raise NetlistError(f"line {no}: .control blocks are refused")
            if head in (".include", ".inc", ".lib"):
                raise NetlistError(f"line {no}: {head} is refused (decks must be self-contained)")
            raise NetlistError(f"line {no}: {tokens[0]} is not supported "
                               "(only .op and .end)")
        if head in ("shell", "exec", "system"):
            raise NetlistError(f"line {no}: shell commands are refused")
        kind = head[0]
        if kind not in "rvi":
            raise NetlistError(
                f"line {no}: element {tokens[0]} is refused; only resistors (R), DC voltage "
                "sources (V) and DC current sources (I) are read")
        if head in seen:
            raise NetlistError(f"line {no}: duplicate element name {tokens[0]} "
                               f"(first on line {seen[head]})")
        seen[head] = no
        if kind == "r":
            if len(tokens) != 4:
                raise NetlistError(f"line {no}: expected 'R<name> <node> <node> <value>'")
            # values and self-loops are checked for all resistors at once below
            r_u.append(node(tokens[1], no))
            r_v.append(node(tokens[2], no))
            r_val.append(tokens[3])
            r_names.append(tokens[0])
            r_line.append(no)
            continue
        rest = tokens[3:]
        if rest and rest[0].lower() == "dc":
            rest = rest[1:]
        if len(tokens) < 4 or len(rest) != 1:
            raise NetlistError(f"line {no}: {tokens[0]}: only DC sources "
                               f"'{tokens[0][0]}<name> <n+> <n-> [DC] <value>' are read")
        value = parse_value(rest[0], f"line {no}: {tokens[0]}")
        if not math.isfinite(value):
            raise NetlistError(f"line {no}: {tokens[0]}: value must be finite")
        a, b = node(tokens[1], no), node(tokens[2], no)
        if kind == "v":
            if vsrc:
                raise NetlistError(f"line {no}: a second voltage source {tokens[0]} "
                                   f"(the first is on line {vsrc[0][4]}); decks must have one")
            if a == b:
                raise NetlistError(f"line {no}: {tokens[0]} connects node {tokens[1]} to itself")
            if value == 0:
                raise NetlistError(f"line {no}: {tokens[0]}: a DC value of 0 V drives nothing")
            vsrc.append((tokens[0], a, b, value, no))
        else:
            isrc.append((tokens[0], a, b, value))
    resistance = _resistances(r_val, r_names, r_line)
    loops = np.flatnonzero(np.asarray(r_u) == np.asarray(r_v))
    if loops.size:
        q = int(loops[0])
        raise NetlistError(f"line {r_line[q]}: {r_names[q]} connects node "
                           f"{next(k for k, i in node_index.items() if i == r_u[q])} to itself")
    if not vsrc:
        raise NetlistError(f"{name}: no voltage source; a deck needs exactly one DC V source")
    vname, p, m, v, _ = vsrc[0]
    n_nodes = max(len(node_index), 2)
    names = [""] * len(node_index)
    for k, i in node_index.items():
        names[i] = k
    net = ResistorNetwork(n_nodes, np.array([r_u, r_v], dtype=np.int64).T.reshape(-1, 2),
                          1.0 / resistance, p, m)
    return Netlist(net, title, v, vname, tuple(names), tuple(r_names),
                   tuple((s, a, b, x) for s, a, b, x in isrc), node_index.get("0"))


def read_netlist(path: str | os.PathLike) -> Netlist:
    """Read a resistor deck safely.

    Parameters
    ----------
    path : path-like
        A SPICE deck: a title line, comments (``*`` lines, ``;`` and
        `` $ `` inline), ``+`` continuation lines, resistors
        ``R<name> n1 n2 value``, one DC voltage source
        ``V<name> n+ n- [DC] value``, DC current sources
        ``I<name> n+ n- [DC] value``, ``.op`` and ``.end``.  Values take
        SPICE suffixes f p n u m k meg g t (case-insensitive; ``M`` is
        milli).  Node names are case-insensitive; ``0`` and ``gnd`` are
        ground.

    Returns
    -------
    Netlist
        The network (source and sink are the voltage source's + and -
        nodes), the source's name and value, and the current sources.

    Raises
    ------
    NetlistError
        Naming the line, for any other element (X, Q, M, D, C, L, ...),
        ``.control`` blocks, ``.include`` and ``.lib``, any other dot card,
        shell commands, resistances that are not positive and finite,
        duplicate element names, and a deck without exactly one voltage
        source.

    See Also
    --------
    write_netlist : the decks condperc writes.
    solve_netlist : solve the parsed deck.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from condperc.circuit import read_netlist
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "divider.cir"
    >>> _ = path.write_text("divider\\nV1 a 0 DC 2\\nR1 a b 1k\\nR2 b 0 1k\\n.op\\n.end\\n")
    >>> nl = read_netlist(path)
    >>> nl.voltage, nl.network.conductance.tolist()
    (2.0, [0.001, 0.001])
    """
    path = Path(path)
    try:
        info = path.stat()
        if not stat.S_ISREG(info.st_mode):
            raise NetlistError(f"{path}: not a regular file (a deck is a text file)")
        if info.st_size > MAX_DECK_BYTES:
            raise NetlistError(f"{path}: {info.st_size} bytes; the limit is {MAX_DECK_BYTES} "
                               "(about 30 million resistors)")
        data = path.read_bytes()
    except FileNotFoundError:
        raise NetlistError(f"{path}: no such file") from None
    except OSError as exc:
        raise NetlistError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise NetlistError(f"{path}: not a UTF-8 text file") from None
    try:
        return parse_netlist(text, str(path))
    except NetlistError as exc:
        msg = str(exc)
        raise NetlistError(msg if msg.startswith(str(path)) else f"{path}: {msg}") from None
