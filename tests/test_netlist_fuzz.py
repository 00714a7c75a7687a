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
