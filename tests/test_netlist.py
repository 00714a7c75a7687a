"""Writing and safely reading SPICE decks, and the example decks in netlists/."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import condperc
from condperc import NetlistError
from condperc.circuit import (
    ResistorNetwork,
    build_network,
    read_netlist,
    solve,
    solve_netlist,
    write_netlist,
    write_transient_netlist,
)
from condperc.circuit._bonds import uniform_bond_history
from condperc.circuit._netlist import parse_netlist, parse_value

NETLISTS = Path(__file__).resolve().parents[1] / "netlists"


def deck(body: str) -> str:
    return "title line\n" + body


# -- values -------------------------------------------------------------------

@pytest.mark.parametrize(("text", "value"), [
    # SPICE suffixes (ngspice manual, "Numbers"): f p n u m k meg g t, case-insensitive,
    # trailing letters ignored
    ("100", 100.0), ("1.5k", 1500.0), ("2MEG", 2e6), ("2meg", 2e6), ("3m", 3e-3),
    ("3M", 3e-3), ("10u", 1e-5), ("4n", 4e-9), ("5p", 5e-12), ("6f", 6e-15),
    ("7g", 7e9), ("8t", 8e12), ("1e3", 1e3), ("2.5e-3k", 2.5), (".5", 0.5),
    ("10kOhm", 1e4), ("100ohm", 100.0), ("-2", -2.0),
])
def test_parse_value(text, value):
    assert parse_value(text) == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize("text", ["abc", "1..2", "", "k1", "0x10", "1k2"])
def test_parse_value_refuses(text):
    with pytest.raises(NetlistError):
        parse_value(text)


# -- reading ------------------------------------------------------------------

def test_hand_deck_with_comments_continuations_and_suffixes():
    nl = parse_netlist(deck(
        "* a comment\n"
        "V1 in 0 DC 2\n"
        "R1 in mid\n"
        "+ 1k ; inline comment\n"
        "rload MID gnd 3K $ another comment\n"
        "R3 mid 0 3k\n"
        ".op\n"
        ".end\n"
        "R9 ignored after end 1\n"))
    assert nl.title == "title line"
    assert (nl.source_name, nl.voltage) == ("V1", 2.0)
    assert nl.node_names == ("in", "0", "mid")   # gnd is ground; names are case-insensitive
    assert nl.resistor_names == ("R1", "rload", "R3")
    # 1k in series with 3k || 3k = 2.5 kOhm (exact)
    sol = solve_netlist(nl)
    assert sol.conductance == pytest.approx(1 / 2500, rel=1e-14)
    assert sol.current == pytest.approx(2 / 2500, rel=1e-14)


def test_current_sources_add_to_the_source_current():
    # V1 = 1 V on node a, R1 = 1 ohm a-b, R2 = 1 ohm b-0, I1 = 1 A from 0 into b
    # (current flows from n+ = 0 through the source to n- = b).  Superposition:
    # b = 1/2 V from V1 + 1/2 V from I1 -> phi_b = 1 V, no current in R1:
    # the source delivers 0 A; the conductance of the network is 1/2 S.
    nl = parse_netlist(deck("V1 a 0 1\nR1 a b 1\nR2 b 0 1\nI1 0 b DC 1\n.end\n"))
    sol = solve_netlist(nl)
    assert sol.conductance == pytest.approx(0.5, rel=1e-15)
    assert sol.current == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize(("body", "line", "match"), [
    ("V1 a 0 1\nR1 a 0 1\nX1 a 0 sub\n", 4, "X1 is refused"),
    ("V1 a 0 1\nQ1 a b 0 npn\n", 3, "Q1 is refused"),
    ("V1 a 0 1\nM1 a b 0 0 nmos\n", 3, "M1 is refused"),
    ("V1 a 0 1\nD1 a 0 dmod\n", 3, "D1 is refused"),
    ("V1 a 0 1\nC1 a 0 1u\n", 3, "C1 is refused"),
    ("V1 a 0 1\nL1 a 0 1m\n", 3, "L1 is refused"),
    ("V1 a 0 1\nR1 a 0 1\n.control\nshell rm -rf /\n.endc\n", 4, ".control"),
    ("V1 a 0 1\n.include /etc/passwd\n", 3, "include"),
    ("V1 a 0 1\n.lib models.lib tt\n", 3, "lib"),
    ("V1 a 0 1\nshell echo hi\n", 3, "shell"),
    ("V1 a 0 1\n!ls\n", 3, "shell"),
    ("V1 a 0 1\nR1 a 0 `echo 1`\n", 3, "shell"),
    ("V1 a 0 1\n.tran 1 10\n", 3, "not supported"),
    ("V1 a 0 1\nR1 a 0 0\n", 3, "positive"),
    ("V1 a 0 1\nR1 a 0 -5\n", 3, "positive"),
    ("V1 a 0 1\nR1 a 0 1e999\n", 3, "positive"),
    ("V1 a 0 1\nR1 a 0 1\nr1 a 0 2\n", 4, "duplicate"),
    ("V1 a 0 1\nV2 a 0 2\nR1 a 0 1\n", 3, "second voltage source"),
    ("V1 a 0 SIN(0 1 1k)\nR1 a 0 1\n", 2, "only DC"),
    ("V1 a 0 AC 1\nR1 a 0 1\n", 2, "only DC"),
    ("V1 a 0 1\nR1 a 0\n", 3, "expected"),
    ("V1 a 0 1\nR1 a a 1\n", 3, "itself"),
    ("V1 a 0 1\nR1 a 0 1 tc=1\n", 3, "expected"),
    ("+ R1 a 0 1\n", 2, "continuation"),
])
def test_unsafe_or_malformed_decks_are_refused_naming_the_line(body, line, match):
    with pytest.raises(NetlistError, match=match) as info:
        parse_netlist(deck(body))
    if match != "continuation":
        assert f"line {line}:" in str(info.value)
    assert "\n" not in str(info.value)


def test_deck_without_voltage_source_is_refused():
    with pytest.raises(NetlistError, match="no voltage source"):
        parse_netlist(deck("R1 a 0 1\n.op\n.end\n"))


def test_read_netlist_file_errors(tmp_path):
    with pytest.raises(NetlistError, match="no such file"):
        read_netlist(tmp_path / "missing.cir")
    bad = tmp_path / "bin.cir"
    bad.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(NetlistError, match="UTF-8"):
        read_netlist(bad)
    x = tmp_path / "x.cir"
    x.write_text(deck("V1 a 0 1\nX1 a 0 sub\n"))
    with pytest.raises(NetlistError, match=r"x\.cir: line 3"):
        read_netlist(x)


# -- writing ------------------------------------------------------------------

def test_round_trip_gives_the_same_network_and_conductance(tmp_path):
    p = condperc.preset("paper", rows=15, cols=15, contact_resistance_model="lognormal")
    net = build_network(uniform_bond_history(15, 15, rng=2), 0.62, p, rng=3)
    path = write_netlist(net, tmp_path / "net.cir", bias_voltage=0.25)
    nl = read_netlist(path)
    assert nl.voltage == 0.25 and nl.source_name == "Vbias"
    ref = solve(net, bias_voltage=0.25)
    got = solve_netlist(nl)
    # resistances are written with 17 digits: the same doubles up to 1/(1/g)
    assert got.conductance == pytest.approx(ref.conductance, rel=1e-14)
    assert got.current == pytest.approx(ref.current, rel=1e-14)
    text = path.read_text()
    assert "* n16 = wire (row 1, col 1)" in text
    assert not list(tmp_path.glob(".*.tmp"))  # atomic write leaves no temporary file


def test_islands_are_left_out_and_counted(tmp_path):
    net = ResistorNetwork.from_edges([(0, 2), (2, 1), (3, 4)], 1.0, 0, 1, n_nodes=5)
    text = write_netlist(net, tmp_path / "i.cir").read_text()
    assert "2 nodes joined to neither electrode are left out" in text
    assert "n3" not in text.split("Vbias")[1]
    assert solve_netlist(read_netlist(tmp_path / "i.cir")).conductance == 0.5


def test_write_netlist_refusals(tmp_path):
    net = ResistorNetwork.from_edges([(0, 1)], 1.0, 0, 1)
    with pytest.raises(condperc.CondpercError, match="history"):
        write_netlist(net, tmp_path / "t.cir", analysis="tran")
    with pytest.raises(condperc.CondpercError, match="analysis"):
        write_netlist(net, tmp_path / "t.cir", analysis="ac")
    hist = uniform_bond_history(4, 4, rng=1)
    with pytest.raises(condperc.CondpercError, match="times"):
        write_transient_netlist(hist, tmp_path / "t.cir", times=[])
    assert not (tmp_path / "t.cir").exists()


def test_transient_deck_structure(tmp_path):
    hist = uniform_bond_history(4, 4, rng=1, t_scale=13.0)
    p = condperc.preset("paper", rows=4, cols=4)
    path = write_netlist(hist, tmp_path / "tran.cir", analysis="tran", params=p,
                         times=np.arange(1.0, 14.0))
    text = path.read_text()
    # one switch and one switch model per contact (24 bonds of a 4 x 4 lattice)
    assert text.count("\nS") == 24 and text.count(".model sw") == 24
    assert ".tran" in text and "Vclk clk 0 PWL(" in text


# -- the example decks ----------------------------------------------------------

EXPECTED = json.loads((NETLISTS / "expected.json").read_text())
OP_DECKS = [name for name, v in EXPECTED.items() if "conductance_S" in v]


@pytest.mark.parametrize("name", OP_DECKS)
def test_example_decks_kirchhoff(name):
    sol = solve_netlist(read_netlist(NETLISTS / name))
    # stored values: examples/make_netlists.py, Kirchhoff backend
    assert sol.conductance == pytest.approx(EXPECTED[name]["conductance_S"], rel=1e-12)
    assert sol.current == pytest.approx(EXPECTED[name]["current_A"], rel=1e-12)
    assert sol.voltage == EXPECTED[name]["voltage_V"]


@pytest.mark.ngspice
@pytest.mark.parametrize("mode", ["shared", "batch"])
@pytest.mark.parametrize("name", OP_DECKS)
def test_example_decks_ngspice(name, mode):
    sol = solve_netlist(read_netlist(NETLISTS / name), backend="ngspice", ngspice_mode=mode)
    assert sol.conductance == pytest.approx(EXPECTED[name]["conductance_S"], rel=1e-9)
    assert sol.current == pytest.approx(EXPECTED[name]["current_A"], rel=1e-9)


@pytest.mark.ngspice
def test_example_transient_deck_in_ngspice():
    # the stored deck is run as regenerated by condperc's writer; it must be
    # byte-identical to what the writer gives for the same history
    from condperc.circuit import ngspice_transient

    exp = EXPECTED["etch10x10_tran.cir"]
    hist = uniform_bond_history(10, 10, rng=13, t_scale=13.0)
    # the stored deck predates wire resistance by default
    p = condperc.preset("paper", rows=10, cols=10, wire_resistance=False)
    current = ngspice_transient(hist, params=p, times=exp["times"]).current
    assert current == pytest.approx(exp["current_A"], rel=1e-6, abs=1e-12)
    body = (NETLISTS / "etch10x10_tran.cir").read_text().split("\n", 1)[1]
    from condperc.circuit._netlist import transient_deck_text

    assert transient_deck_text(hist, p, times=exp["times"])[0].split("\n", 1)[1] == body


@pytest.mark.ngspice
def test_example_transient_deck_prints_in_plain_batch_mode(tmp_path):
    # `ngspice -b deck.cir`, no raw file: the deck's own .print line is all the output
    import shutil
    import subprocess

    exp = EXPECTED["etch10x10_tran.cir"]
    text = (NETLISTS / "etch10x10_tran.cir").read_text()
    offset = float(text.split("etch time + ", 1)[1].split(";", 1)[0])
    proc = subprocess.run([shutil.which("ngspice"), "-b", str(NETLISTS / "etch10x10_tran.cir")],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120, check=True,
                          stdin=subprocess.DEVNULL)
    rows = []
    for line in proc.stdout.splitlines():
        cells = line.split()
        if len(cells) == 4 and cells[0].isdigit():  # index, time, v(clk), vbias#branch
            rows.append([float(c) for c in cells[1:]])
    rows = np.array(rows)
    assert rows.shape[0] > 1000  # the .tran step is a thousandth of the etch
    assert np.allclose(rows[:, 1], rows[:, 0], rtol=1e-5, atol=1e-6)  # the clock is the time
    for t, current in zip(exp["times"], exp["current_A"], strict=True):
        # the printed row at the snapshot time (the last of equal printed times);
        # 6 printed digits, so the stored Kirchhoff current to 1e-5
        near = np.flatnonzero(np.isclose(rows[:, 0], t + offset, rtol=2e-6, atol=0))
        assert near.size, f"no printed time point at t = {t}"
        assert -rows[near[-1], 2] == pytest.approx(current, rel=1e-5, abs=1e-12)


@pytest.mark.parametrize("backend", ["kirchhoff", pytest.param("ngspice",
                                                                marks=pytest.mark.ngspice)])
def test_current_source_in_a_floating_deck(backend):
    # no ground node: V1 = 1 V across R1 = 2 ohm, I1 = 0.5 A from a through the
    # source to b.  KCL at a: J = (Va - Vb)/R1 + 0.5 = 1.0 A; G = 1/R1 = 0.5 S
    nl = parse_netlist(deck("V1 a b DC 1\nR1 a b 2\nI1 a b 0.5\n.op\n.end\n"))
    assert nl.ground is None
    sol = solve_netlist(nl, backend=backend)
    assert sol.conductance == pytest.approx(0.5, rel=1e-12)
    assert sol.current == pytest.approx(1.0, rel=1e-12)


def test_current_source_without_a_return_path_is_refused():
    # I1 drives 1 A into an island (nodes c, d) that touches nothing else
    nl = parse_netlist(deck("V1 a 0 1\nR1 a 0 1\nR2 c d 1\nI1 0 c 1\n.end\n"))
    with pytest.raises(NetlistError, match="I1"):
        solve_netlist(nl)
