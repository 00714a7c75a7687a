"""Resistor networks from contact graphs, and their conductance.

The concepts, in the order data flows through them:

Networks
    :class:`ResistorNetwork` (node pairs, conductances, two electrodes);
    :func:`build_network` turns the contacts of a contact history present
    at etch time ``t`` into one (contact, electrode and wire resistances);
    :func:`contact_resistances` draws the per-contact resistances (or takes
    them from the junction physics of :mod:`condperc.conduction`);
    :func:`wire_resistivity` is the wires' resistivity with its size effect.
Solving
    :func:`solve` with ``backend="kirchhoff"`` (condperc's sparse solver:
    trimming, series-parallel reduction, sparse Cholesky (CHOLMOD when
    scikit-sparse is installed, else qdldl), spectral PCG for nearly
    complete lattices, AMG-CG when very large) or ``backend="ngspice"`` (PySpice shared
    library or ``ngspice -b``); the result is a :class:`CircuitSolution`.
    :class:`SolverOptions` holds the method, tolerances and thresholds.
    :func:`conductance_history` gives G(t) over an etch (by default at every
    snapshot, ``times="steps"``), reusing work between times, as a
    :class:`ConductanceCurve`; :func:`ngspice_transient` gives I(t) from one
    ngspice transient run, as a :class:`TransientCurrent`.
Electrode layouts
    ``Params.electrodes``: bus bars (``"edges"``), ``"four_point"`` (two
    inner sense lines) or ``"van_der_pauw"`` (four corner contacts);
    :func:`measure` -> :class:`Measurement` (the layout's conductance and
    the sheet conductance in S/sq), :func:`van_der_pauw_sheet_resistance`,
    :func:`layout_decks` (the ``.op`` decks of a layout, with its sense
    nodes), :func:`sense_columns`, :func:`sheet_factor`.
Netlists
    :func:`write_netlist` (a SPICE ``.op`` deck of one network),
    :func:`write_transient_netlist` (one ``.tran`` deck of a whole etch,
    each contact a switch closing at its formation time),
    :func:`read_netlist` (a safe parser returning a :class:`Netlist`),
    :func:`solve_netlist` (conductance and source current of a deck).
Validation
    :func:`conductance_exponent`: t/nu of random bond percolation at p_c.
"""

from ._deck import DeckSolution, solve_netlist
from ._dispatch import BACKENDS, solve
from ._exponent import ConductanceExponent, conductance_exponent
from ._history_solve import ConductanceCurve, conductance_history, etch_steps, step_times
from ._kirchhoff import kirchhoff_solve, reduced_size
from ._layouts import (
    LAYOUTS,
    SENSE_RESISTANCE,
    Measurement,
    corner_blocks,
    layout_decks,
    measure,
    sense_columns,
    sheet_factor,
    van_der_pauw_sheet_resistance,
)
from ._netlist import Netlist, read_netlist, write_netlist, write_transient_netlist
from ._network import (
    ResistorNetwork,
    TunnelPairs,
    build_network,
    contact_resistance_quantiles,
    contact_resistances,
    tunnel_pairs,
    wire_resistivity,
)
from ._options import METHODS, SolverOptions
from ._solution import CircuitSolution
from ._spice import TransientCurrent, ngspice_available, ngspice_transient
from ._warmup import warm_up

__all__ = [
    "BACKENDS",
    "LAYOUTS",
    "METHODS",
    "SENSE_RESISTANCE",
    "CircuitSolution",
    "ConductanceCurve",
    "ConductanceExponent",
    "DeckSolution",
    "Measurement",
    "Netlist",
    "ResistorNetwork",
    "SolverOptions",
    "TransientCurrent",
    "TunnelPairs",
    "build_network",
    "conductance_exponent",
    "conductance_history",
    "contact_resistance_quantiles",
    "contact_resistances",
    "corner_blocks",
    "etch_steps",
    "kirchhoff_solve",
    "layout_decks",
    "measure",
    "ngspice_available",
    "ngspice_transient",
    "read_netlist",
    "reduced_size",
    "sense_columns",
    "sheet_factor",
    "solve",
    "solve_netlist",
    "step_times",
    "tunnel_pairs",
    "van_der_pauw_sheet_resistance",
    "wire_resistivity",
    "write_netlist",
    "write_transient_netlist",
]

warm_up()  # the first solve of a process costs what every later one does
