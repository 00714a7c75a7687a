"""The ngspice backend against the Kirchhoff backend.

Both backends must agree to 1e-9 relative (the issue's requirement) on
hand-solvable circuits, lattices and random networks with islands; the
transient deck of an etch must give I(t) = bias G(t) to 1e-6.
"""

from __future__ import annotations

import shutil
import sys

import numpy as np
import pytest

import condperc
from condperc.circuit import (
    ResistorNetwork,
    build_network,
    conductance_history,
    ngspice_transient,
    solve,
)
from condperc.circuit._bonds import lattice_bonds, uniform_bond_history

pytestmark = pytest.mark.ngspice
MODES = ["shared", "batch"]


def _networks():
    # exact results in tests/test_circuit.py; here only agreement is checked
    yield "series-parallel", ResistorNetwork.from_edges([(0, 1), (1, 2), (0, 2)],
                                                        [1.0, 2.0, 1.0], 0, 2)
    yield "wheatstone", ResistorNetwork.from_edges(
        [(0, 1), (0, 2), (1, 3), (2, 3), (1, 2)], 1 / np.array([1, 2, 3, 4, 5.0]), 0, 3)
    rows, cols = 12, 9
    b = lattice_bonds(rows, cols)
    hist = condperc.ContactHistory(rows, cols, condperc.Contacts(b[:, 0], b[:, 1],
                                                                 np.zeros(len(b))))
    p = condperc.preset("paper", rows=rows, cols=cols, electrode_resistance=0.0)
    yield "lattice", build_network(hist, 0.0, p)
    rng = np.random.default_rng(7)
    for q in range(3):
        n = 80
        e = rng.integers(0, n, (130, 2))
        e = e[e[:, 0] != e[:, 1]]
        yield f"random{q}", ResistorNetwork.from_edges(e, rng.lognormal(0, 1.5, len(e)), 0, 1,
                                                       n_nodes=n)
    p = condperc.preset("paper", rows=20, cols=20, contact_resistance_model="lognormal")
    yield "percolating", build_network(uniform_bond_history(20, 20, rng=3), 0.6, p, rng=4)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize(("name", "net"), list(_networks()), ids=lambda x: x
                         if isinstance(x, str) else "")
def test_backends_agree(name, net, mode):
    ref = solve(net, bias_voltage=0.1)
    sol = solve(net, backend="ngspice", bias_voltage=0.1, ngspice_mode=mode)
    assert sol.backend == "ngspice" and sol.method == f"ngspice-{mode}"
    assert sol.conductance == pytest.approx(ref.conductance, rel=1e-9, abs=1e-300)
    live = ~np.isnan(ref.potentials)
    # islands are left out of the deck: both backends leave them undefined
    assert np.array_equal(np.isnan(sol.potentials), ~live)
    assert sol.potentials[live] == pytest.approx(ref.potentials[live], rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("mode", MODES)
def test_no_path_is_zero_in_ngspice_too(mode):
    net = ResistorNetwork.from_edges([(0, 2), (1, 3)], 1.0, 0, 1, n_nodes=4)
    g = solve(net, backend="ngspice", ngspice_mode=mode).conductance
    assert g == 0.0 and not np.signbit(g)  # no -0.0 either


@pytest.mark.parametrize("mode", MODES)
def test_transient_deck_matches_g_of_t(mode):
    hist = uniform_bond_history(10, 10, rng=5, t_scale=13.0)
    p = condperc.preset("paper", rows=10, cols=10, contact_resistance_model="lognormal")
    times = np.arange(1.0, 14.0)
    g = conductance_history(hist, times=times, params=p, rng=9).conductance
    tr = ngspice_transient(hist, params=p, times=times, ngspice_mode=mode, rng=9)
    t, current = tr.times, tr.current
    assert np.array_equal(t, times)
    assert g[0] == 0 and g[-1] > 0
    # I(t) = bias G(t) to 1e-6; open switches leak bias/roff each (1e-15 S)
    assert current == pytest.approx(p.bias_voltage * g, rel=1e-6, abs=1e-12)


def test_contact_times_equal_to_snapshot_times():
    # contacts forming exactly at a snapshot time are closed at that time
    hist = condperc.ContactHistory(1, 3, condperc.Contacts([0, 1], [1, 2], [2.0, 3.0]))
    p = condperc.preset("paper", rows=1, cols=3, electrode_resistance=0.0,
                        wire_resistance=False)
    times = np.array([1.0, 2.0, 3.0, 4.0])
    current = ngspice_transient(hist, params=p, times=times).current
    # two 100-ohm contacts in series from t = 3 on: G = 1/200 S (exact)
    assert current == pytest.approx([0, 0, 0.1 / 200, 0.1 / 200], abs=1e-12)


def _rss_kib() -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0  # pragma: no cover


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_shared_mode_memory_is_flat():
    # each run removes its circuit and plots; after a warm-up the resident
    # size must not grow by more than a few MiB over 150 runs of a 20 x 20 array
    p = condperc.preset("paper", rows=20, cols=20)
    net = build_network(uniform_bond_history(20, 20, rng=1), 0.7, p)
    for _ in range(20):
        solve(net, backend="ngspice")
    before = _rss_kib()
    for _ in range(150):
        solve(net, backend="ngspice")
    assert _rss_kib() - before < 8 * 1024


def test_missing_ngspice_is_one_clear_error(monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    net = ResistorNetwork.from_edges([(0, 1)], 1.0, 0, 1)
    with pytest.raises(condperc.BackendUnavailableError, match="apt-get install ngspice"):
        solve(net, backend="ngspice", ngspice_mode="batch")


def test_missing_pyspice_is_one_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "PySpice.Spice.NgSpice.Shared", None)
    net = ResistorNetwork.from_edges([(0, 1)], 1.0, 0, 1)
    with pytest.raises(condperc.BackendUnavailableError, match="pip install"):
        solve(net, backend="ngspice", ngspice_mode="shared")


@pytest.mark.parametrize(("options", "changes"), [
    (".options gmin=1e-9", False), (".options reltol=0.1", False),
    (".options reltol=1e-12", False), (".options rshunt=1e9", True),
])
def test_ngspice_options_on_resistor_networks(options, changes):
    # a linear network converges in one Newton step: gmin (junctions only) and
    # reltol (the stopping test) change nothing; rshunt adds a resistor from
    # every node to ground and does change the answer (so the line is read)
    from condperc.circuit._netlist import deck_text
    from condperc.circuit._spice import run_deck

    p = condperc.preset("paper", rows=20, cols=20, contact_resistance_model="lognormal",
                        contact_resistance_sigma=2.0)
    net = build_network(uniform_bond_history(20, 20, rng=3), 0.62, p, rng=4)
    ref = solve(net).conductance
    g = -run_deck(deck_text(net, comments=False, extra=(options,)), mode="batch")["i(vbias)"][-1]
    assert bool(abs(g - ref) / ref > 1e-6) == changes
    if not changes:
        assert g == pytest.approx(ref, rel=1e-9)


def test_only_the_version_record_is_filtered():
    # PySpice 1.5 logs "Unsupported Ngspice version 39" when it creates its
    # instance; condperc drops that record there, and nothing else
    import logging

    from condperc.circuit._spice import _DropVersionWarning

    def record(msg):
        return logging.LogRecord("PySpice", logging.WARNING, __file__, 1, msg, None, None)

    f = _DropVersionWarning()
    assert not f.filter(record("Unsupported Ngspice version 39"))
    assert f.filter(record("Unit is None for x"))
    logger = logging.getLogger("PySpice.Spice.NgSpice.Shared.NgSpiceShared")
    assert not any(isinstance(x, _DropVersionWarning) for x in logger.filters)
