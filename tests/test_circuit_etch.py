"""Circuits of real etches from the mechanics (condperc.simulate_etch)."""

from __future__ import annotations

import numpy as np
import pytest

import condperc
from condperc.circuit import (
    build_network,
    conductance_history,
    ngspice_transient,
    read_netlist,
    solve,
)
from condperc.cli.main import main

# one xdist worker runs this module (pytest --dist loadgroup), so its
# module-scoped results are computed once
pytestmark = pytest.mark.xdist_group("circuit-etch")


@pytest.fixture(scope="module")
def run():
    # an 8 x 8 free array of the paper preset, welded bundles (the subject here is
    # the circuit); seed 2 spans before t = 13
    return condperc.simulate_etch(condperc.preset("paper", rows=8, cols=8, boundary="free",
                                                  contact_model="welded"),
                                  rng=2)


@pytest.mark.parametrize("model", ["fixed", "lognormal", "two_population"])
def test_rayleigh_monotonicity_on_an_etch(run, model):
    # contacts are only added and every element is a conductance: G(t) never
    # decreases (Rayleigh's monotonicity law)
    # (wire resistance off: the edge wires' resistance grows with the etch)
    p = run.params.replace(contact_resistance_model=model, wire_resistance=False)
    g = conductance_history(run, times=run.times, params=p, rng=1).conductance
    assert g[0] == 0.0 and g[-1] > 0.0
    assert np.all(np.diff(g) >= -1e-12 * g[-1])


def test_wire_resistance_lowers_g_and_uses_exposed_lengths(run):
    t = float(run.times[-1])
    g0 = solve(build_network(run, t, run.params.replace(wire_resistance=False))).conductance
    p = run.params.replace(wire_resistance=True, size_effect="none")
    g1 = solve(build_network(run, t, p)).conductance
    # an extra series resistance can only lower G (Rayleigh), and by little:
    # rho L / (pi R^2) ~ 2.2e-8 * 6.5e-7 / 1.26e-15 = 11 ohm per edge wire (bulk rho)
    assert 0 < g1 < g0
    lengths = run.exposed_lengths(t)
    assert lengths.shape == (64,) and np.all(lengths > 0)


@pytest.mark.ngspice
def test_etch_both_backends_and_transient(run):
    t = float(run.times[-1])
    net = build_network(run, t)
    ref = solve(net, bias_voltage=run.params.bias_voltage)
    ng = solve(net, backend="ngspice", bias_voltage=run.params.bias_voltage)
    assert ng.conductance == pytest.approx(ref.conductance, rel=1e-9)
    g = conductance_history(run, times=run.times).conductance
    current = ngspice_transient(run, times=run.times).current
    assert current == pytest.approx(run.params.bias_voltage * g, rel=1e-6, abs=1e-12)


def test_netlist_cli_on_a_saved_run(run, tmp_path, capsys):
    saved = tmp_path / "run.npz"
    run.save(saved)
    deck = tmp_path / "run_t13.cir"
    assert main(["netlist", str(saved), "--t", "13", "-o", str(deck)]) == 0
    capsys.readouterr()
    nl = read_netlist(deck)
    assert nl.voltage == run.params.bias_voltage
    ref = solve(build_network(run, 13.0)).conductance
    # 17-digit resistances in the deck: the same network to round-off
    assert solve(nl.network).conductance == pytest.approx(ref, rel=1e-13)
    assert "wire (row 0, col 0)" in deck.read_text()


def test_steps_of_an_etch_are_every_dt_and_equal_fresh_solves(run):
    # times="steps": every multiple of dt to the last snapshot, and the snapshots;
    # each value against a fresh solve of the network of that time
    curve = conductance_history(run, rng=4)
    n = int(np.floor(run.times[-1] / run.params.dt + 1e-9))
    assert curve.times.size == np.union1d(np.round(run.params.dt * np.arange(1, n + 1), 12),
                                          run.times).size
    assert set(run.times.tolist()) <= set(curve.times.tolist())
    r = condperc.circuit.contact_resistances(run, run.params, rng=4)
    pick = np.linspace(0, curve.times.size - 1, 25).astype(int)
    ref = np.array([condperc.circuit.solve(condperc.circuit.build_network(
        run, t, run.params, resistances=r)).conductance for t in curve.times[pick]])
    nz = ref > 0
    assert nz.any() and np.all(curve.conductance[pick][~nz] == 0)
    assert np.max(np.abs(curve.conductance[pick][nz] / ref[nz] - 1)) <= 1e-9
