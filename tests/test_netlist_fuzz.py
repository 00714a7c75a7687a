"""Property tests of the deck reader: it never fails except with NetlistError,
and what condperc writes reads back to the same network."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from condperc import NetlistError
from condperc.circuit import ResistorNetwork, solve, solve_netlist
from condperc.circuit._netlist import deck_text, parse_netlist

TOKENS = st.sampled_from([
    "R1", "r2", "V1", "I1", "X1", "C1", "L1", "Q1", ".op", ".end", ".control", ".endc",
    ".include", ".lib", ".tran", "shell", "+", "*", ";", "$", "`ls`", "!", "0", "gnd", "a",
    "B", "n1", "1k", "2meg", "-1", "0", "1e999", "nan", "inf", "1_0", "DC", "AC", "SIN(0",
    "1)", "10kOhm", "\t", "é", "\\", "=", "r=5",
])
LINE = st.lists(TOKENS, min_size=0, max_size=6).map(" ".join)


@settings(max_examples=300, deadline=None)
@given(st.lists(LINE, min_size=0, max_size=12))
def test_reader_fails_only_with_netlist_error(lines):
    text = "title\n" + "\n".join(lines) + "\n"
    try:
        nl = parse_netlist(text)
    except NetlistError as exc:
        assert "\n" not in str(exc)  # one line
        return
    # whatever it accepts is a resistor deck with exactly one voltage source
    assert nl.voltage != 0 and np.all(nl.network.conductance > 0)


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 30), st.integers(0, 60), st.integers(0, 2**32 - 1))
def test_written_decks_read_back_to_the_same_conductance(n, m, seed):
    rng = np.random.default_rng(seed)
    e = rng.integers(0, n, (m, 2))
    e = e[e[:, 0] != e[:, 1]].reshape(-1, 2)
    g = rng.lognormal(0.0, 3.0, len(e))
    net = ResistorNetwork.from_edges(e, g, 0, 1, n_nodes=n)
    nl = parse_netlist(deck_text(net, bias=0.5))
    ref = solve(net, bias_voltage=0.5)
    got = solve_netlist(nl)
    # 17 significant digits per resistance: the same doubles up to the rounding of
    # 1/(1/g), one ulp per element; conductances spread over e^(+-9) (sigma = 3)
    # amplify that by the Laplacian's condition number (seen: 2e-13), so 1e-10.
    assert got.conductance == pytest.approx(ref.conductance, rel=1e-10)
    assert got.voltage == 0.5


# -- the vectorised scan (condperc.circuit._deckscan) against the line reader ----------

GOOD_NODE = st.sampled_from(["0", "gnd", "GND", "a", "A", "n1", "N1", "b+", "x[1]", "n.2",
                             "q:3", "n_4", "#5", "x" * 9, "Y" * 12, "r1"])
GOOD_VALUE = st.sampled_from(["100", "1k", "2MEG", "1e3", "+5", ".5", "10kOhm", "2.5e-3k",
                              "0.30000000000000004", "1" * 20])
SEP = st.sampled_from([" ", "  ", "\t", " \t"])
# lines and tokens the line reader refuses or reads differently from a plain line
RISKY_LINE = st.sampled_from([
    "+ 1k", "R1 a b 1 ; c", "R9 a b 1 $ c", "C1 a b 1", "R9 a b", "R9 a b 1 2", "!ls",
    "R9 a `b` 1", "V9 a b", "V9 a b 1", "I9 a b DC", "R9 a a 1", "R9 a b 0", "R9 a b -1",
    "R9 a b inf", "R9 a b nan", "R9 a b 1e999", "R9 a b 1_0", "R9 a b abc", "R9 bad! b 1",
    "R9 a\x0bb 1", "R9 a b 1\r", "R9 a b 1\x7f", "R9 é b 1", "R9 a b 1k2",
    "R" + "z" * 70 + " a b 1", "R9 " + "y" * 70 + " b 1", "R9 a b " + "1" * 70, ".tran 1",
    ".op 1", ".end `ls`", ".endc", ".END", "V9 a b DC 0", "V9 a b 2 3", "r1 x y 1", "* ; ok",
])


@st.composite
def _deck_lines(draw):
    """A valid deck's lines (one V source), then up to two risky lines put anywhere."""
    lines = []
    for k in range(draw(st.integers(0, 8))):
        sep = draw(SEP)
        kind = draw(st.sampled_from("rrrrrri*-."))
        if kind == "r":
            lines.append(sep.join([draw(st.sampled_from("rR")) + str(k), draw(GOOD_NODE),
                                   draw(GOOD_NODE), draw(GOOD_VALUE)]))
        elif kind == "i":
            lines.append(sep.join([f"I{k}", draw(GOOD_NODE), draw(GOOD_NODE),
                                   draw(st.sampled_from(["DC 1m", "dc 2", "3k"]))]))
        elif kind == "*":
            lines.append(draw(st.sampled_from(["* comment", "* a ; b", "*`ls`", "* $ x"])))
        elif kind == "-":
            lines.append(draw(st.sampled_from(["", "  ", "\t"])))
        else:
            lines.append(draw(st.sampled_from([".op", ".OP"])))
    vline = " ".join(["Vbias", draw(GOOD_NODE), draw(GOOD_NODE),
                      draw(st.sampled_from(["DC 1", "dc 0.1", "2k", "DC -1"]))])
    lines.insert(draw(st.integers(0, len(lines))), vline)
    lines = [draw(st.sampled_from(["", "", " ", "\t"])) + x for x in lines]
    if draw(st.booleans()):
        lines.append(draw(st.sampled_from([".end", ".END", " .end extra"])))
        lines.append(draw(st.sampled_from(["R1 a a -1", "garbage `ls`", "+ more", ""])))
    for _ in range(draw(st.integers(0, 2))):
        lines.insert(draw(st.integers(0, len(lines))), draw(RISKY_LINE))
    return lines


def _fields(nl):
    net = nl.network
    return (nl.title, nl.voltage, nl.source_name, nl.node_names, nl.resistor_names,
            nl.current_sources, nl.ground, net.n_nodes, net.source, net.sink,
            net.edges.tolist(), net.conductance.tolist())


@settings(max_examples=500, deadline=None)
@given(_deck_lines(), st.sampled_from(["\n", "\r\n"]),
       st.sampled_from(["title", " Title ", ""]))
def test_the_vectorised_scan_reads_what_the_line_reader_reads(lines, eol, title):
    """parse_netlist takes the scan's result only when it equals the line reader's;
    every other deck (errors included) is read line by line."""
    from condperc.circuit._deckscan import scan_deck
    from condperc.circuit._netlist import _from_scan, _parse_lines
    text = title + eol + eol.join(lines) + eol
    scan = scan_deck(text)
    fast = None if scan is None else _from_scan(scan)
    try:
        ref = _parse_lines(text, "netlist")
    except NetlistError:
        assert fast is None, text
        return
    if fast is not None:
        assert _fields(fast) == _fields(ref), text


def test_the_scan_reads_what_condperc_writes():
    """A written deck (comments, one V source, 17-digit values) takes the scan."""
    from condperc.circuit._deckscan import scan_deck
    from condperc.circuit._netlist import _from_scan, _parse_lines
    rng = np.random.default_rng(4)
    e = rng.integers(0, 40, (120, 2))
    e = e[e[:, 0] != e[:, 1]]
    net = ResistorNetwork.from_edges(e, rng.lognormal(0.0, 2.0, len(e)), 0, 1, n_nodes=40)
    text = deck_text(net, bias=0.3)
    fast = _from_scan(scan_deck(text))
    assert fast is not None
    assert _fields(fast) == _fields(_parse_lines(text, "netlist"))
    assert _fields(parse_netlist(text)) == _fields(fast)
