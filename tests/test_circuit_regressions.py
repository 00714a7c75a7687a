"""Circuit regressions, each found by running the pipeline."""

import numpy as np
import pytest

from condperc.circuit import ResistorNetwork, solve


@pytest.mark.ngspice
def test_ngspice_on_a_network_without_a_path():
    # Two islands, no path from source 0 to sink 3 (the README tour on a 20x20 etch
    # at t = 13, where nothing spans): ngspice's round-off currents of ~5e-18 A
    # failed the KCL check, whose scale was the (noise) largest branch current.
    net = ResistorNetwork.from_edges(np.array([[0, 1], [2, 3]]), np.array([0.01, 0.01]),
                                     0, 3, n_nodes=4)
    sol = solve(net, backend="ngspice", bias_voltage=0.1)
    assert abs(sol.conductance) < 1e-12 * 0.01
    assert solve(net, backend="kirchhoff", bias_voltage=0.1).conductance == 0.0


def test_kcl_scale_is_floored_by_the_bias():
    net = ResistorNetwork.from_edges(np.array([[0, 1]]), np.array([1.0]), 0, 1, n_nodes=2)
    from condperc.circuit._solution import kcl_check

    # potentials off by 1e-12 V on a 1 S resistor at 1 V: a residual of 0, scale 1 A
    _, current, residual, scale = kcl_check(net, np.array([1.0, 1e-12]), 1.0)
    assert scale == pytest.approx(1.0) and residual == 0.0
    assert current == pytest.approx(1.0)

