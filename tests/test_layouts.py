"""Electrode layouts (bus bars, four-point, van der Pauw) and sheet conductance."""

from __future__ import annotations

import math

import numpy as np
import pytest

import condperc as cp
from condperc.circuit import (
    conductance_history,
    layout_decks,
    measure,
    read_netlist,
    sense_columns,
    solve,
    van_der_pauw_sheet_resistance,
)
from condperc.circuit._bonds import lattice_bonds, uniform_bond_history
from condperc.cli.main import main


def full_lattice(rows, cols):
    b = lattice_bonds(rows, cols)
    return cp.ContactHistory(rows, cols, cp.Contacts(b[:, 0], b[:, 1], np.zeros(len(b))))


def params(layout, rows, cols, **kw):
    # a free boundary: point contacts on the corner wires (a rigid corner wire never
    # touches anything)
    return cp.preset("paper", rows=rows, cols=cols, electrodes=layout,
                     **{"boundary": "free", **kw})


# -- van der Pauw's equation -------------------------------------------------

def test_van_der_pauw_symmetric_sample():
    # R1 = R2 = R: R_s = pi R / ln 2 (van der Pauw 1958, Eq. 4)
    assert van_der_pauw_sheet_resistance(3.0, 3.0) == pytest.approx(3 * math.pi / math.log(2),
                                                                    rel=1e-15)


@pytest.mark.parametrize("ratio", [1.5, 10.0, 1e3])
def test_van_der_pauw_correction_factor(ratio):
    # R_s = pi (R1 + R2) / (2 ln 2) f, where f solves
    # cosh((r - 1) / (r + 1) ln 2 / f) = exp(ln 2 / f) / 2 (van der Pauw 1958, Eq. 5):
    # an independent form of the same equation
    r1, r2 = ratio, 1.0
    f = van_der_pauw_sheet_resistance(r1, r2) / (math.pi * (r1 + r2) / (2 * math.log(2)))
    x = math.log(2) / f
    assert math.cosh((ratio - 1) / (ratio + 1) * x) == pytest.approx(math.exp(x) / 2,
                                                                     rel=1e-12)
    assert 0 < f < 1


def test_van_der_pauw_needs_positive_resistances():
    with pytest.raises(cp.CondpercError, match="positive"):
        van_der_pauw_sheet_resistance(-1.0, 1.0)


# -- hand-solvable circuits ------------------------------------------------------

@pytest.mark.parametrize("r_el", [0.0, 10.0, 1e4])
def test_van_der_pauw_on_a_ring_of_four(r_el):
    # 2 x 2 wires, four bonds of 100 ohm: current A -> B splits between the bond AB
    # and the path A-D-C-B (3 R); V_D - V_C = V/3, I = 4V/(3R), so R1 = R2 = R/4 and
    # R_s = pi R / (4 ln 2), whatever the contact resistance (point contacts)
    p = params("van_der_pauw", 2, 2, electrode_resistance=r_el, wire_resistance=False)
    m = measure(full_lattice(2, 2), 1.0, p)
    assert m.sense_voltages == pytest.approx((25.0, 25.0), rel=1e-13)
    assert m.conductance == pytest.approx(4 * math.log(2) / (math.pi * 100.0), rel=1e-13)


@pytest.mark.parametrize("r_el", [0.0, 10.0, 1e4])
def test_four_point_on_a_chain(r_el):
    # one row of 4 wires, 3 contacts of 100 ohm: sense columns 1 and 2 (a quarter in),
    # V_1 - V_2 = I R, so G_4p = 1/R exactly; the bus bars' resistance (with the edge
    # wires' own) only lowers I
    assert sense_columns(4) == (1, 2)
    hist = cp.ContactHistory(1, 4, cp.Contacts([0, 1, 2], [1, 2, 3], [0.0, 0.0, 0.0]))
    m = measure(hist, 5.0, params("four_point", 1, 4, electrode_resistance=r_el))
    assert m.conductance == pytest.approx(0.01, rel=1e-13)
    assert m.sheet_conductance == pytest.approx(0.01, rel=1e-13)  # 1 square


@pytest.mark.parametrize("size", [4, 9, 16])
def test_uniform_lattice_four_point_is_g_and_ignores_the_electrodes(size):
    # a uniform lattice: every column an equipotential, so the sense lines read
    # the lattice alone: G_sheet = g = 1/100 S to 1e-9 for any electrode resistance
    hist = full_lattice(size, size)
    values = [measure(hist, 13.0, params("four_point", size, size,
                                         electrode_resistance=r_el)).sheet_conductance
              for r_el in (0.0, 10.0, 1e4)]
    np.testing.assert_allclose(values, 0.01, rtol=1e-9)


def test_uniform_lattice_van_der_pauw_converges_to_the_two_point_value():
    # corner contacts on a discrete lattice: R_s -> 1/g as L grows, with an error
    # falling as L^-2 (measured: 8.5 %, 2.6 %, 0.69 %, 0.18 %, 0.044 % at L = 4..64)
    errors = []
    for size in (4, 8, 16, 32, 64):
        p = params("van_der_pauw", size, size, wire_resistance=False)
        errors.append(1.0 - measure(full_lattice(size, size), 1.0, p).sheet_conductance / 0.01)
    errors = np.array(errors)
    assert np.all(errors > 0) and errors[-1] < 5e-4
    ratios = errors[1:] / errors[:-1]
    assert np.all((ratios > 0.2) & (ratios < 0.32)), ratios
    # the bus bars' two-point value tends to the same g (1 - 2 R_e / ((L - 1) R))
    p = params("edges", 64, 64, wire_resistance=False)
    edges = measure(full_lattice(64, 64), 1.0, p).sheet_conductance
    assert edges == pytest.approx(0.01 * 63 * 100 / (63 * 100 + 20), rel=1e-12)


def test_block_corner_contacts_converge_too():
    # 2 x 2 corner blocks (what a rigid boundary needs): the finite contacts add an
    # error that also falls as L^-2 (measured 0.16 % at L = 32, 0.043 % at 64)
    errors = []
    for size in (32, 64):
        p = params("van_der_pauw", size, size, wire_resistance=False, corner_contact_size=2,
                   boundary="rigid")
        errors.append(1.0 - measure(full_lattice(size, size), 1.0, p).sheet_conductance / 0.01)
    assert 0 < errors[1] < 5e-4 and 0.2 < errors[1] / errors[0] < 0.32
    with pytest.raises(cp.ParameterError, match="rigid"):
        params("van_der_pauw", 8, 8, boundary="rigid")


def test_van_der_pauw_ignores_electrode_resistance_in_a_random_network():
    hist = uniform_bond_history(12, 12, rng=5, t_scale=1.0)
    values = [measure(hist, 0.8, params("van_der_pauw", 12, 12, electrode_resistance=r_el,
                                        contact_resistance_model="lognormal"),
                      rng=3).conductance for r_el in (0.0, 10.0, 1e4)]
    assert values[0] > 0
    np.testing.assert_allclose(values, values[0], rtol=1e-9)


def test_no_path_is_zero_and_history_matches_measure():
    hist = uniform_bond_history(8, 8, rng=7, t_scale=13.0)
    times = np.arange(0.0, 14.0)
    for layout in ("four_point", "van_der_pauw"):
        p = params(layout, 8, 8)
        g = conductance_history(hist, times=times, params=p).conductance
        assert g[0] == 0.0 and g[-1] > 0
        ref = [measure(hist, t, p).conductance for t in times]
        np.testing.assert_allclose(g, ref, rtol=1e-14, atol=0)


# -- ngspice against the Kirchhoff solver, and the exported decks -------------------

LAYOUTS = ("edges", "four_point", "van_der_pauw")


@pytest.mark.ngspice
@pytest.mark.parametrize("layout", LAYOUTS)
def test_kirchhoff_and_ngspice_measure_alike(layout):
    hist = uniform_bond_history(8, 8, rng=11, t_scale=1.0)
    p = params(layout, 8, 8, contact_resistance_model="lognormal")
    ref = measure(hist, 0.9, p, rng=2)
    ng = measure(hist, 0.9, p, rng=2, backend="ngspice")
    assert ref.conductance > 0  # every corner joined at p = 0.9 for this seed
    assert ng.conductance == pytest.approx(ref.conductance, rel=1e-9)
    assert ng.sense_voltages == pytest.approx(ref.sense_voltages, rel=1e-9)


def _deck_value(text, layout, rows, cols, solver):
    """The layout's quantity from one deck: (i, v_a - v_b) by Kirchhoff or ngspice."""
    import re

    from condperc.circuit._spice import _voltage, run_deck

    probe = re.search(r"\(v\((\w+)\) - v\((\w+)\)\)", text)
    a, b = probe.group(1), probe.group(2)
    if solver == "ngspice":
        vec = run_deck(text, mode="batch")
        volts = [0.0 if n == "0" else _voltage(vec, n) for n in (a, b)]
        return -float(vec["i(vbias)"][-1]), volts[0] - volts[1]
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "deck.cir"
        path.write_text(text)
        nl = read_netlist(path)
    sol = solve(nl.network, bias_voltage=nl.voltage)
    idx = {name: k for k, name in enumerate(nl.node_names)}
    return sol.current, sol.potentials[idx[a]] - sol.potentials[idx[b]]


@pytest.mark.ngspice
@pytest.mark.parametrize(("layout", "size"), [("four_point", 1), ("van_der_pauw", 1),
                                              ("van_der_pauw", 2)])
def test_exported_decks_give_the_measurement(layout, size):
    # each deck solved by Kirchhoff and by ngspice (1e-9), and the layout's value from
    # the decks against measure() (1e-8: the sense lines' 1e12-ohm resistors draw ~1e-10)
    rows = cols = 8
    hist = uniform_bond_history(rows, cols, rng=11, t_scale=1.0)
    p = params(layout, rows, cols, contact_resistance_model="lognormal",
               corner_contact_size=size)
    ref = measure(hist, 0.9, p, rng=2)
    decks = layout_decks(hist, 0.9, p, rng=2)
    assert [s for s, _ in decks] == ([""] if layout == "four_point" else ["_AB", "_BC"])
    ratios = []
    for _, text in decks:
        kir = _deck_value(text, layout, rows, cols, "kirchhoff")
        ng = _deck_value(text, layout, rows, cols, "ngspice")
        assert ng == pytest.approx(kir, rel=1e-9)
        ratios.append(kir[1] / kir[0])
    if layout == "four_point":
        assert 1 / ratios[0] == pytest.approx(ref.conductance, rel=1e-8)
    else:
        assert ratios == pytest.approx(list(ref.sense_voltages), rel=1e-8)


def test_netlist_cli_writes_one_deck_per_configuration(tmp_path, capsys, monkeypatch):
    hist = uniform_bond_history(6, 6, rng=4, t_scale=13.0)
    p = params("van_der_pauw", 6, 6)
    from condperc.cli import netlist as netlist_cli

    monkeypatch.setattr(netlist_cli, "load_run", lambda path: _WithParams(hist, p))
    (tmp_path / "src").mkdir()
    monkeypatch.chdir(tmp_path / "src")
    (tmp_path / "src" / "run.nc").touch()  # the CLI checks the file exists before loading
    assert main(["netlist", "run.nc", "--t", "10", "-o", str(tmp_path / "vdp.cir")]) == 0
    assert "van_der_pauw deck" in capsys.readouterr().out
    assert sorted(x.name for x in tmp_path.glob("*.cir")) == ["vdp_AB.cir", "vdp_BC.cir"]
    assert main(["netlist", "run.nc", "--transient", "-o", str(tmp_path / "t.cir")]) == 2
    assert "bus bars" in capsys.readouterr().err


class _WithParams(cp.ContactHistory):
    """A contact history that carries its parameters, as an EtchRun does."""

    def __init__(self, history, params):
        super().__init__(history.rows, history.cols, history.contacts)
        object.__setattr__(self, "params", params)


# -- parameters ---------------------------------------------------------------

def test_layout_parameters_are_checked(capsys):
    with pytest.raises(cp.ParameterError, match="four_point needs cols >= 4"):
        params("four_point", 5, 3)
    with pytest.raises(cp.ParameterError, match="background_conductance"):
        params("van_der_pauw", 5, 5, background_conductance=1e-6)
    assert main(["params", "--set", "electrodes=corners"]) == 2
    assert capsys.readouterr().err.count("\n") == 1
