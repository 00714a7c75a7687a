"""The result of a circuit solve, and its Kirchhoff-current-law check.

Shared by both backends (:mod:`._kirchhoff`, :mod:`._spice`); the dispatcher
over them is :mod:`._dispatch`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from .._errors import CondpercError, ConvergenceError
from ..units import format_si
from ._network import ResistorNetwork
from ._options import DEFAULT_OPTIONS

__all__ = ["CircuitSolution", "kcl_check"]


@dataclass(frozen=True, eq=False)
class CircuitSolution:
    """The DC operating point of a :class:`ResistorNetwork` under a bias.

    Attributes
    ----------
    conductance : float
        Conductance between the electrodes (S); exactly 0 when no path
        joins them.
    current : float
        Current (A) the bias source drives into the network at the source
        electrode, ``conductance * voltage``.  (SPICE reports the branch
        current of the source, ``-current``.)
    voltage : float
        Bias (V): the source electrode's potential; the sink is at 0.
    potentials : ndarray of float64, shape (n_nodes,)
        Node potentials (V).  NaN for nodes connected to neither electrode,
        whose potential is undefined.
    currents : ndarray of float64, shape (M,)
        Current (A) in each resistor, from ``edges[:, 0]`` to
        ``edges[:, 1]``; 0 in floating islands.
    kcl_residual : float
        Largest imbalance of Kirchhoff's current law (A) at any node other
        than the electrodes.
    backend : str
        ``"kirchhoff"`` or ``"ngspice"``.
    method : str
        How it was solved, e.g. ``"cholmod+nd"``, ``"splu"``, ``"amg-cg"``,
        ``"exact"`` (nothing left to factorise), ``"positive-elimination"``
        (conductances spread over more than 6 decades), ``"no path"``,
        ``"ngspice-shared"`` or ``"ngspice-batch"``.
    n_unknowns : int
        Size of the linear system that was solved (after reductions for
        the Kirchhoff backend).

    See Also
    --------
    solve : makes one.
    ResistorNetwork : what was solved.

    Examples
    --------
    >>> from condperc.circuit import ResistorNetwork, solve
    >>> sol = solve(ResistorNetwork.from_edges([(0, 1), (1, 2)], 1.0, 0, 2), bias_voltage=1.0)
    >>> sol.conductance, sol.resistance, sol.potentials.tolist()
    (0.5, 2.0, [1.0, 0.5, 0.0])
    """

    conductance: float
    current: float
    voltage: float
    potentials: np.ndarray
    currents: np.ndarray
    kcl_residual: float
    backend: str
    method: str
    n_unknowns: int

    @property
    def resistance(self) -> float:
        """``1 / conductance`` (ohm), ``inf`` without a path."""
        return math.inf if self.conductance == 0 else 1.0 / self.conductance

    def __repr__(self) -> str:
        """One line: G, I at the bias, size, how it was solved, the KCL residual."""
        return (f"CircuitSolution(G = {format_si(self.conductance, 'S')}, "
                f"I = {format_si(self.current, 'A')} at {format_si(self.voltage, 'V')}, "
                f"{self.currents.size} resistors, {self.backend}/{self.method}, "
                f"KCL residual {self.kcl_residual:.2g} A)")

    def to_dataframe(self, network: ResistorNetwork | None = None):
        """A :class:`pandas.DataFrame`, one row per resistor: its current (A).

        With the ``network`` that was solved, also the two nodes, the
        conductance (S) and, for networks built from a contact history, the
        (row, col) of the wire at each end (-1 for an electrode).
        """
        import pandas as pd  # heavy (0.4 s): loaded by the first table, not with condperc

        cols = {"current_A": np.asarray(self.currents)}
        if network is not None:
            if network.n_resistors != self.currents.size:
                raise CondpercError(f"network: has {network.n_resistors} resistors, the "
                                    f"solution {self.currents.size}")
            cols = {"node_a": network.edges[:, 0], "node_b": network.edges[:, 1],
                    "conductance_S": network.conductance, **cols}
            if network.wire is not None:
                wa, wb = network.wire[network.edges[:, 0]], network.wire[network.edges[:, 1]]
                cols.update(row_a=wa[:, 0], col_a=wa[:, 1], row_b=wb[:, 0], col_b=wb[:, 1])
        return pd.DataFrame(cols)

    def to_xarray(self, network: ResistorNetwork | None = None):
        """The same as :meth:`to_dataframe`, as an :class:`xarray.Dataset` over ``resistor``."""
        ds = self.to_dataframe(network).rename_axis("resistor").to_xarray()
        ds.attrs.update(conductance_S=self.conductance, current_A=self.current,
                        voltage_V=self.voltage, backend=self.backend, method=self.method)
        return ds


@numba.njit(cache=True)
def _branch_currents(n, u, v, g, phi):  # pragma: no cover (jit)
    """Current in each resistor (0 where an end is NaN) and the net current out of each node."""
    currents = np.zeros(u.size)
    out = np.zeros(n)
    for e in range(u.size):
        pa, pb = phi[u[e]], phi[v[e]]
        if np.isnan(pa) or np.isnan(pb):
            continue
        i = g[e] * (pa - pb)
        currents[e] = i
        out[u[e]] += i
        out[v[e]] -= i
    return currents, out


def kcl_check(net: ResistorNetwork, potentials: np.ndarray, voltage: float, *,
              tolerance: float = DEFAULT_OPTIONS.kcl_tolerance):
    """Branch currents, source current and KCL residual from node potentials.

    Returns ``(currents, current, residual, scale)`` where ``scale`` is the
    largest branch current, floored at the current the best-conducting
    resistor would carry across the full bias (so that round-off in a
    network that carries no current, e.g. ngspice's 1e-18 A when no path
    joins the electrodes, is not taken for a violation).  Raises
    :class:`ConvergenceError` if the residual exceeds ``tolerance * scale``.
    """
    currents, net_out = _branch_currents(net.n_nodes, net.edges[:, 0], net.edges[:, 1],
                                         net.conductance, potentials)
    current = float(net_out[net.source])
    net_out[[net.source, net.sink]] = 0.0
    residual = float(np.abs(net_out).max())
    scale = float(np.abs(currents).max()) if currents.size else 0.0
    if net.conductance.size:
        scale = max(scale, abs(float(voltage)) * float(net.conductance.max()))
    if residual > tolerance * scale:
        raise ConvergenceError(
            f"Kirchhoff current law residual {residual:.3g} A exceeds "
            f"{tolerance:g} of the largest branch current {scale:.3g} A"
        )
    return currents, current, residual, scale
