"""Solving a parsed deck: conductance, and the current through its voltage source."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from .._deprecation import warn_deprecated
from .._errors import NetlistError
from ._dispatch import solve
from ._netlist import Netlist, _fmt
from ._spice import run_deck

__all__ = ["DeckSolution", "solve_netlist"]


@dataclass(frozen=True)
class DeckSolution:
    """What ``condperc solve`` prints for a deck.

    Attributes
    ----------
    conductance : float
        Conductance (S) of the resistor network between the voltage
        source's terminals (current sources open).
    current : float
        Current (A) the voltage source delivers from its + terminal into
        the circuit, current sources included (SPICE's ``i(V)`` is
        ``-current``).
    voltage : float
        The source's DC value (V).
    backend, method : str

    See Also
    --------
    solve_netlist : makes one.
    read_netlist : the deck it solves.

    Examples
    --------
    >>> from condperc.circuit import DeckSolution
    >>> DeckSolution(0.5, 0.05, 0.1, "kirchhoff", "exact").current
    0.05
    """

    conductance: float
    current: float
    voltage: float
    backend: str
    method: str


def _source_current_mna(nl: Netlist) -> float:
    """Current delivered by the voltage source with the current sources on (nodal analysis)."""
    net = nl.network
    n = net.n_nodes
    u, v, g = net.edges[:, 0], net.edges[:, 1], net.conductance
    p, m = net.source, net.sink
    links_u = np.concatenate((u, [p]))
    links_v = np.concatenate((v, [m]))
    adj = sp.coo_matrix((np.ones(links_u.size), (links_u, links_v)), shape=(n, n))
    n_comp, lab = connected_components(adj, directed=False)
    inject = np.zeros(n)
    for _, a, b, x in nl.current_sources:
        inject[a] -= x
        inject[b] += x
    ref = np.full(n_comp, -1)
    if nl.ground is not None:
        ref[lab[nl.ground]] = nl.ground
    if ref[lab[m]] < 0:
        ref[lab[m]] = m
    for k in range(n):
        if ref[lab[k]] < 0:
            ref[lab[k]] = k
    for c in range(n_comp):
        members = lab == c
        if nl.ground is None or lab[nl.ground] != c:
            if abs(inject[members].sum()) > 0:
                names = [s for s, a, b, _ in nl.current_sources if members[a] or members[b]]
                raise NetlistError(f"current source {names[0]}: its current has no DC path "
                                   "back to ground")
    is_ref = np.zeros(n, dtype=bool)
    is_ref[ref] = True
    unknown = np.flatnonzero(~is_ref)
    col = np.full(n, -1)
    col[unknown] = np.arange(unknown.size)
    j = unknown.size  # column of the source current
    rows, cols, vals = [], [], []
    for a, b in ((u, v), (v, u)):
        ra = col[a]
        ok = ra >= 0
        rows.append(ra[ok])
        cols.append(ra[ok])
        vals.append(g[ok])
        cb = col[b]
        ok2 = ok & (cb >= 0)
        rows.append(ra[ok2])
        cols.append(cb[ok2])
        vals.append(-g[ok2])
    rhs = np.zeros(j + 1)
    rhs[:j] = inject[unknown]
    # KCL: sum g (phi_i - phi_j) = inject_i + J [i == p] - J [i == m]
    for node, sign in ((p, -1.0), (m, 1.0)):
        if col[node] >= 0:
            rows.append(np.array([col[node]]))
            cols.append(np.array([j]))
            vals.append(np.array([sign]))
    # constraint phi_p - phi_m = V
    for node, sign in ((p, 1.0), (m, -1.0)):
        if col[node] >= 0:
            rows.append(np.array([j]))
            cols.append(np.array([col[node]]))
            vals.append(np.array([sign]))
    rhs[j] = nl.voltage
    a = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(j + 1, j + 1))
    x = spla.spsolve(a, rhs)
    if not np.all(np.isfinite(x)):
        raise NetlistError("the deck has no unique DC solution")
    return float(x[j])


def _deck_text_with_sources(nl: Netlist) -> str:
    net = nl.network
    ground = net.sink if nl.ground is None else nl.ground  # a floating deck: reference V-
    names = [("0" if k == ground else f"n{k}") for k in range(net.n_nodes)]
    lines = ["condperc: regenerated deck",
             f"vbias {names[net.source]} {names[net.sink]} DC {_fmt(nl.voltage)}"]
    for e, (a, b) in enumerate(net.edges):
        lines.append(f"r{e + 1} {names[a]} {names[b]} {_fmt(1.0 / net.conductance[e])}")
    for q, (_, a, b, x) in enumerate(nl.current_sources):
        lines.append(f"i{q + 1} {names[a]} {names[b]} DC {_fmt(x)}")
    lines += [".op", ".end"]
    return "\n".join(lines) + "\n"


def solve_netlist(nl: Netlist, *args, backend: str = "kirchhoff",
                  ngspice_mode: str = "shared") -> DeckSolution:
    """Conductance and source current of a parsed deck.

    Without current sources the current is ``conductance * voltage`` from
    :func:`condperc.circuit.solve`.  With them, the Kirchhoff backend adds
    a nodal analysis of the whole deck (each part floating from ground is
    referenced to one of its nodes), and the ngspice backend runs a deck
    regenerated from the parsed elements.

    Parameters
    ----------
    nl : Netlist
        A deck parsed by :func:`read_netlist`.
    backend : {"kirchhoff", "ngspice"}
    ngspice_mode : {"shared", "batch"}
        How the ngspice backend runs ngspice.

    Returns
    -------
    DeckSolution

    Raises
    ------
    NetlistError
        When a current source has no DC path, or the deck has no unique DC
        solution.
    BackendUnavailableError
        When ngspice is asked for and not installed.

    See Also
    --------
    read_netlist : parse a deck safely.
    solve : the network alone.

    Examples
    --------
    Two 100-ohm resistors in series under 0.1 V:

    >>> import tempfile, pathlib
    >>> from condperc.circuit import ResistorNetwork, read_netlist, solve_netlist, write_netlist
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> path = write_netlist(ResistorNetwork.from_edges([(0, 1), (1, 2)], 0.01, 0, 2),
    ...                      folder / "two.cir")
    >>> sol = solve_netlist(read_netlist(path))
    >>> sol.conductance, sol.current
    (0.005, 0.0005)
    """
    if args:
        if len(args) > 1:
            raise TypeError("solve_netlist() takes 1 positional argument")
        warn_deprecated("solve_netlist(nl, backend)", "solve_netlist(nl, backend=...)")
        backend = args[0]
    sol = solve(nl.network, backend=backend, bias_voltage=nl.voltage, ngspice_mode=ngspice_mode)
    current = sol.current
    if nl.current_sources:
        if backend == "ngspice":
            vec = run_deck(_deck_text_with_sources(nl), mode=ngspice_mode)
            current = 0.0 - float(vec["i(vbias)"][-1])  # no -0.0
        else:
            current = _source_current_mna(nl)
    return DeckSolution(sol.conductance, current, nl.voltage, sol.backend, sol.method)
