"""G(t) over a whole etch: every value equals a fresh solve, and the API around it.

The reference for every number is a fresh ``solve(build_network(...))`` at the
same time with the same contact resistances (or a hand-solved circuit, named
where used); nothing here is timed (benchmarks/circuits.py measures the cost).
"""

from __future__ import annotations

import numpy as np
import pytest

import condperc
from condperc import ContactHistory, Contacts
from condperc.circuit import (
    ConductanceCurve,
    ResistorNetwork,
    SolverOptions,
    build_network,
    conductance_history,
    contact_resistances,
    kirchhoff_solve,
    solve,
    step_times,
)
from condperc.circuit._bonds import uniform_bond_history


def _fresh(hist, times, p, rng):
    r = contact_resistances(hist, p, rng=rng)
    return np.array([solve(build_network(hist, t, p, resistances=r)).conductance for t in times])


@pytest.mark.parametrize("wire_resistance", [False, True])
def test_every_time_equals_a_fresh_solve(wire_resistance):
    # 200 times on a 20 x 21 bond history: the skipped times (no new contact on the
    # current-carrying block) and the solved ones all match a fresh solve
    hist = uniform_bond_history(20, 21, rng=11, t_scale=13.0)
    p = condperc.preset("paper", rows=20, cols=21, contact_resistance_model="lognormal",
                        wire_resistance=wire_resistance)
    times = np.linspace(0.0, 13.0, 200)
    curve = conductance_history(hist, times=times, params=p, rng=3)
    ref = _fresh(hist, times, p, 3)
    assert np.all((curve.conductance == 0) == (ref == 0))
    nz = ref > 0
    assert np.max(np.abs(curve.conductance[nz] / ref[nz] - 1)) <= 1e-9
    assert curve.n_solves <= np.count_nonzero(nz)
    if not wire_resistance:
        # new bonds that only lengthen dead ends or dangling clusters leave G as it
        # was: those times are known without a solve
        assert curve.n_solves < np.count_nonzero(nz)


def test_a_dead_end_and_a_dangling_cluster_leave_g_unchanged():
    # 3 x 4 array of 1-ohm contacts, edge columns merged into the electrodes (wire
    # r * 4 + c).  By hand: t = 1 the row 0-1-2-3, three in series: G = 1/3 S;
    # t = 2 a dead end 1-5; t = 3 a square 5-6-10-9 hanging from it: G unchanged;
    # t = 4 the contact 6-2 closes 1-5-(5-6 || 5-9-10-6)-6-2 in parallel with 1-2:
    # R = 1 + (1 + 3/4 + 1) || 1 + 1 = 41/15 ohm, G = 15/41 S
    i = [0, 1, 2, 1, 5, 6, 10, 9, 6]
    j = [1, 2, 3, 5, 6, 10, 9, 5, 2]
    t_on = [1.0, 1.0, 1.0, 2.0, 3.0, 3.0, 3.0, 3.0, 4.0]
    hist = ContactHistory(3, 4, Contacts(i, j, t_on), times=np.array([1.0, 2.0, 3.0, 4.0]))
    p = condperc.preset("paper", rows=3, cols=4, electrode_resistance=0.0,
                        wire_resistance=False, contact_resistance=1.0)
    curve = conductance_history(hist, params=p)  # times="steps": the four snapshots
    assert curve.times.tolist() == [1.0, 2.0, 3.0, 4.0]
    np.testing.assert_allclose(curve.conductance, [1 / 3, 1 / 3, 1 / 3, 15 / 41], rtol=1e-14)
    assert curve.n_solves == 2  # t = 2, 3 add no resistor to the current-carrying block


def test_steps_needs_snapshots_and_times_keep_their_shape():
    hist = ContactHistory(6, 6, uniform_bond_history(6, 6, rng=1).contacts)  # no snapshots
    with pytest.raises(condperc.CondpercError, match="no snapshot times"):
        conductance_history(hist)
    assert step_times(ContactHistory(2, 2, times=[1.0, 2.0])).tolist() == [1.0, 2.0]
    p = condperc.preset("paper", rows=6, cols=6)
    times = np.array([[0.5, 0.9], [0.7, 0.2]])
    curve = conductance_history(hist, times=times, params=p)
    assert curve.conductance.shape == (2, 2)
    np.testing.assert_allclose(curve.conductance.ravel(), _fresh(hist, times.ravel(), p, None),
                               rtol=1e-12)


def test_curve_result_and_its_tables():
    hist = uniform_bond_history(8, 8, rng=2)
    p = condperc.preset("paper", rows=8, cols=8)
    curve = conductance_history(hist, times=[0.3, 0.9], params=p)
    assert isinstance(curve, ConductanceCurve) and len(curve) == 2
    assert curve.bias_voltage == p.bias_voltage
    np.testing.assert_array_equal(curve.current, p.bias_voltage * curve.conductance)
    assert repr(curve).startswith("ConductanceCurve(2 times, G(t_last) = ")
    df = curve.to_dataframe()
    assert df.index.name == "t" and list(df.columns) == ["conductance_S", "current_A"]
    ds = curve.to_xarray()
    assert ds["conductance_S"].attrs["units"] == "S" and ds.attrs["backend"] == "kirchhoff"


def test_the_old_forms_warn_and_still_work():
    hist = uniform_bond_history(8, 8, rng=2)
    p = condperc.preset("paper", rows=8, cols=8)
    new = conductance_history(hist, times=[0.9], params=p).conductance
    with pytest.warns(DeprecationWarning, match="conductance_history"):
        old = conductance_history(hist, [0.9], p)
    assert isinstance(old, np.ndarray) and old.tolist() == new.tolist()
    net = ResistorNetwork.from_edges([(0, 1), (1, 2)], 1.0, 0, 2)  # 1/2 S by hand
    with pytest.warns(DeprecationWarning, match="bias_voltage"):
        sol = solve(net, bias=2.0)
    assert (sol.conductance, sol.current) == (0.5, 1.0)
    with pytest.warns(DeprecationWarning, match="positional"):
        sol = solve(net, "kirchhoff")
    assert sol.voltage == 1.0  # condperc 0.1 applied 1 V without a bias
    with pytest.warns(DeprecationWarning, match="kirchhoff_solve"):
        assert kirchhoff_solve(net, 3.0).current == 1.5


def test_solver_options_are_validated_and_used():
    with pytest.raises(condperc.CondpercError, match="method"):
        SolverOptions(method="lu")
    with pytest.raises(condperc.CondpercError, match="kcl_tolerance"):
        SolverOptions(kcl_tolerance=0.0)
    assert repr(SolverOptions(method="splu")) == "SolverOptions(method='splu')"
    # a 40 x 40 full lattice of 100-ohm contacts between merged columns: G = 40/39 x
    # 1/100 S (40 parallel chains of 39 resistors); every method gives it
    b = condperc.percolation.lattice_bonds(40, 40)
    hist = ContactHistory(40, 40, Contacts(b[:, 0], b[:, 1], np.zeros(len(b))))
    p = condperc.preset("paper", rows=40, cols=40, electrode_resistance=0.0,
                        wire_resistance=False, contact_resistance=100.0)
    net = build_network(hist, 0.0, p)
    for method in ("splu", "qdldl", "spectral"):
        if method == "qdldl":
            pytest.importorskip("qdldl")
        sol = solve(net, options=SolverOptions(method=method))
        assert sol.conductance == pytest.approx(40 / 39 / 100, rel=1e-11)
    assert solve(net, options=SolverOptions(spectral_min=10**9)).method != "spectral-pcg"
    assert solve(net).method == "spectral-pcg"  # auto: a complete lattice of 1520 unknowns
