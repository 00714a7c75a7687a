"""Conductance at extreme ratios of resistances.

References are exact: conductances are floats, hence rationals, and the
effective conductance of a small network is computed with
:class:`fractions.Fraction` by Gaussian elimination of its Laplacian, with
no rounding at all.
"""

from __future__ import annotations

import json
from fractions import Fraction

import numpy as np
import pytest

import condperc
from condperc.circuit import ResistorNetwork, _spice, conductance_history, solve
from condperc.cli.main import main
from condperc.percolation import random_bond_history


def _exact_potentials(n, edges, g, source, sink, voltage=1):
    """Node potentials in exact rational arithmetic (None where undefined)."""
    lap = [[Fraction(0)] * n for _ in range(n)]
    for (a, b), x in zip(edges, g, strict=True):
        x = Fraction(float(x))
        lap[a][a] += x
        lap[b][b] += x
        lap[a][b] -= x
        lap[b][a] -= x
    # nodes joined to an electrode: the rest float and are left out
    reach = {source, sink}
    grow = True
    while grow:
        grow = False
        for a, b in edges:
            if (a in reach) != (b in reach):
                reach |= {int(a), int(b)}
                grow = True
    unknown = sorted(reach - {source, sink})
    rows = [[lap[i][j] for j in unknown] + [-lap[i][source] * voltage] for i in unknown]
    m = len(unknown)
    for c in range(m):
        p = next(r for r in range(c, m) if rows[r][c] != 0)
        rows[c], rows[p] = rows[p], rows[c]
        for r in range(m):
            if r != c and rows[r][c] != 0:
                f = rows[r][c] / rows[c][c]
                rows[r] = [x - f * y for x, y in zip(rows[r], rows[c], strict=True)]
    phi = {source: Fraction(voltage), sink: Fraction(0)}
    for c, i in enumerate(unknown):
        phi[i] = rows[c][m] / rows[c][c]
    return phi


def _exact_conductance(n, edges, g, source, sink):
    phi = _exact_potentials(n, edges, g, source, sink)
    return sum((Fraction(float(x)) * phi[b] for (a, b), x in zip(edges, g, strict=True)
                if a == sink and b in phi), Fraction(0)) + \
        sum((Fraction(float(x)) * phi[a] for (a, b), x in zip(edges, g, strict=True)
             if b == sink and a in phi), Fraction(0))


SERIES = "c\nV1 a 0 DC 1\nR1 a b 1u\nR2 b 0 1T\n"


@pytest.mark.parametrize("deck, resistance", [
    (SERIES, 1e-6 + 1e12),                                   # the deck
    ("c\nV1 a 0 DC 1\nR1 a b 1T\nR2 b 0 1u\n", 1e12 + 1e-6),  # tiny one at the sink
    ("c\nV1 a 0 DC 1\nR1 a b 1u\nR2 b c 1T\nR3 c 0 1u\nR4 b c 1T\n", 5e11 + 2e-6),
])
@pytest.mark.slow
def test_series_deck_with_tiny_and_huge_resistors(tmp_path, capsys, deck, resistance):
    # resistances of 1e12 ohm and more in series must not round the conductance to 0
    path = tmp_path / "c.cir"
    path.write_text(deck)
    assert main(["solve", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["conductance_S"] == pytest.approx(1 / resistance, rel=1e-9)
    assert out["current_A"] == pytest.approx(1 / resistance, rel=1e-9)


def _random_network(rng):
    n = int(rng.integers(3, 12))
    e = rng.integers(0, n, (int(rng.integers(n - 1, 3 * n)), 2))
    e = e[e[:, 0] != e[:, 1]]
    g = 10.0 ** rng.uniform(-15, 15, len(e))
    return n, e, g


def test_random_decks_spread_over_thirty_decades_match_exact_arithmetic():
    # measured worst 5e-16 over 3000 such decks (1.4e-12 before the change, 3e-11
    # with the potentials next to the source; the chain s-x-k with a ratio of 4e5
    # was one of them)
    rng = np.random.default_rng(20)
    checked = 0
    for _ in range(400):
        n, e, g = _random_network(rng)
        if len(e) == 0:
            continue
        sol = solve(ResistorNetwork.from_edges(e, g, 0, n - 1))
        ref = _exact_conductance(n, e, g, 0, n - 1)
        if ref == 0:  # no path
            assert str(sol.conductance) == "0.0"
            continue
        assert abs(Fraction(sol.conductance) - ref) <= Fraction(1, 10**13) * ref
        checked += 1
    assert checked > 200


def test_branch_currents_match_exact_arithmetic():
    # the currents come from differences carried through the elimination, not from
    # potentials near V subtracted: measured worst 3.6e-12 of the largest current
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(150):
        n, e, g = _random_network(rng)
        net = ResistorNetwork.from_edges(e, g, 0, n - 1) if len(e) else None
        if net is None:
            continue
        sol = solve(net, bias_voltage=1.0)
        if sol.conductance == 0.0:
            continue
        phi = _exact_potentials(n, e, g, 0, n - 1)
        exact = [Fraction(float(x)) * (phi[a] - phi[b]) if a in phi and b in phi
                 else Fraction(0) for (a, b), x in zip(e, g, strict=True)]
        scale = max(abs(c) for c in exact)
        err = max(abs(Fraction(float(c)) - x) for c, x in zip(sol.currents, exact, strict=True))
        assert err <= Fraction(1, 10**10) * scale
        assert sol.kcl_residual <= 1e-8 * float(scale)
        checked += 1
    assert checked > 50


@pytest.mark.parametrize("contact_resistance", [1e14, 1e9])
def test_tiny_electrode_resistance_equals_zero(contact_resistance):
    # the 8 x 8 reproduction: with 1e-6 Ohm electrodes G was 0 in every run
    # with 1e14 Ohm contacts and 20 % low with 1e9.  A 1e-6 Ohm lead changes the
    # conductance by ~1e-15 relative (~1e-9 with 100 Ohm contacts), so it must equal the 0 Ohm
    # electrode case, which has one conductance only and is solved by Cholesky.
    times = np.linspace(0.3, 1.0, 15)
    spanning = 0
    for seed in range(4):
        hist = random_bond_history(8, 8, rng=seed, times=times)
        g = {}
        for r_el in (1e-6, 0.0):
            p = condperc.preset("paper", rows=8, cols=8, boundary="free",
                                contact_resistance=contact_resistance,
                                electrode_resistance=r_el, wire_resistance=False)
            g[r_el] = conductance_history(hist, times=times, params=p).conductance
        np.testing.assert_allclose(g[1e-6], g[0.0], rtol=1e-12, atol=0)
        spanning += int(np.count_nonzero(g[0.0]))
        assert np.all((g[0.0] > 0) == (g[1e-6] > 0))
    assert spanning > 20


def test_json_never_prints_infinity(tmp_path, capsys):
    path = tmp_path / "big.cir"
    path.write_text("c\nV1 a 0 DC 1e308\nR1 a 0 1e-10\n")
    assert main(["solve", str(path), "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert len(captured.err.strip().splitlines()) == 1
    assert "current_A is inf" in captured.err


def test_ngspice_round_off_without_a_path_becomes_zero(monkeypatch):
    # ngspice reports round-off such as -7.3e-16 A when nothing joins the electrodes;
    # the run is faked here (potentials of the two islands, that current), so the
    # test needs no ngspice
    net = ResistorNetwork.from_edges([(0, 2), (2, 3), (4, 1)], [1.0, 2.0, 3.0], 0, 1)

    names = _spice._node_names(net)
    island_potential = {0: 1.0, 2: 1.0, 3: 1.0, 4: 0.0, 1: 0.0}

    def fake_run_deck(text, mode="shared", timeout=None):
        out = {f"v({names[k]})": np.array([x]) for k, x in island_potential.items()}
        out["i(vbias)"] = np.array([7.3e-16])
        return out

    monkeypatch.setattr(_spice, "run_deck", fake_run_deck)
    sol = _spice.ngspice_solve(net, bias_voltage=1.0)
    assert sol.conductance == 0.0 and sol.current == 0.0
    assert str(sol.conductance) == "0.0"  # not -0.0


@pytest.mark.ngspice
def test_ngspice_gives_exact_zero_without_a_path():
    net = ResistorNetwork.from_edges([(0, 2), (2, 3), (4, 1)], [1e6, 1e-14, 1.0], 0, 1)
    for mode in ("shared", "batch"):
        sol = solve(net, backend="ngspice", ngspice_mode=mode)
        assert str(sol.conductance) == "0.0"
