"""Resistor networks from contact graphs, and their conductance.

The concepts, in the order data flows through them:

Networks
    :class:`ResistorNetwork` (node pairs, conductances, two electrodes);
    :func:`build_network` turns the contacts of a contact history present
    at etch time ``t`` into one (contact, electrode and wire resistances);
    :func:`contact_resistances` draws the per-contact resistances.
Solving
    :func:`solve` with ``backend="kirchhoff"`` (condperc's sparse solver:
    trimming, series-parallel reduction, Cholesky with nested dissection,
    AMG-CG when very large) or ``backend="ngspice"`` (PySpice shared
    library or ``ngspice -b``); the result is a :class:`CircuitSolution`.
    :func:`conductance_history` gives G(t) over an etch, reusing work
    between times.
Netlists
    :func:`write_netlist` (a SPICE ``.op`` deck of one network),
    :func:`write_transient_netlist` (one ``.tran`` deck of a whole etch,
    each contact a switch closing at its formation time),
    :func:`read_netlist` (a safe parser returning a :class:`Netlist`).
Validation
    :func:`conductance_exponent`: t/nu of random bond percolation at p_c.
"""

from ._history_solve import conductance_history
from ._kirchhoff import kirchhoff_solve, reduced_size
from ._network import ResistorNetwork, build_network, contact_resistances
from ._solution import BACKENDS, CircuitSolution, solve

__all__ = [
    "BACKENDS",
    "CircuitSolution",
    "ResistorNetwork",
    "build_network",
    "conductance_history",
    "contact_resistances",
    "kirchhoff_solve",
    "reduced_size",
    "solve",
]
