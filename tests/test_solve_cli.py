"""``condperc solve`` and ``condperc netlist`` from the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

import condperc
import condperc.cli.netlist
from condperc.circuit import build_network, read_netlist, solve
from condperc.circuit._bonds import uniform_bond_history
from condperc.cli.main import main

HAND = "hand deck\nV1 in 0 DC 2\nR1 in mid 1k\nR2 mid 0 3k\nR3 mid 0 3k\n.op\n.end\n"


@pytest.fixture
def hand(tmp_path):
    path = tmp_path / "hand.cir"
    path.write_text(HAND)
    return path


@pytest.mark.parametrize("backend", ["kirchhoff", pytest.param("ngspice",
                                                                marks=pytest.mark.ngspice)])
def test_solve_json(hand, capsys, backend):
    assert main(["solve", str(hand), "--backend", backend, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # 1k + 3k || 3k = 2.5 kOhm (exact); 2 V across it
    assert out["conductance_S"] == pytest.approx(1 / 2500, rel=1e-12)
    assert out["current_A"] == pytest.approx(2 / 2500, rel=1e-12)
    assert out["voltage_V"] == 2.0
    assert out["backend"] == backend


def test_solve_text(hand, capsys):
    assert main(["solve", str(hand)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["conductance_S", repr(1 / 2500)]
    assert lines[2].split() == ["voltage_V", "2.0"]


@pytest.mark.parametrize("backend", ["kirchhoff", pytest.param("ngspice",
                                                                marks=pytest.mark.ngspice)])
@pytest.mark.parametrize("body", [
    "V1 a 0 1\nR1 a 0 1\n.control\nshell touch /tmp/condperc-pwned\n.endc\n.end\n",
    "V1 a 0 1\n.include /etc/passwd\n.end\n",
    "V1 a 0 1\nX1 a 0 sub\n.end\n",
    "R1 a 0 1\n.end\n",
])
def test_unsafe_decks_are_refused_by_both_backends(tmp_path, capsys, backend, body):
    path = tmp_path / "bad.cir"
    path.write_text("bad\n" + body)
    assert main(["solve", str(path), "--backend", backend]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("condperc solve: error: ")
    assert captured.err.count("\n") == 1


def test_netlist_cli_op_and_transient(tmp_path, capsys, monkeypatch):
    # a random bond history stands in for a saved etch run (its contacts span)
    hist = uniform_bond_history(6, 6, rng=4, t_scale=13.0)
    monkeypatch.setattr(condperc.cli.netlist, "load_run", lambda path: hist)
    out = tmp_path / "run_t10.cir"
    assert main(["netlist", "run.nc", "--t", "10", "-o", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    p = condperc.preset("paper")
    ref = solve(build_network(hist, 10.0, p), bias_voltage=p.bias_voltage)
    nl = read_netlist(out)
    assert nl.voltage == p.bias_voltage
    assert solve(nl.network, bias_voltage=nl.voltage).conductance == pytest.approx(ref.conductance,
                                                                           rel=1e-13)
    tran = tmp_path / "run.cir"
    assert main(["netlist", "run.nc", "--transient", "-o", str(tran)]) == 0
    assert ".tran" in tran.read_text()


def test_netlist_cli_errors_write_nothing(tmp_path, capsys, monkeypatch):
    out = tmp_path / "x.cir"
    monkeypatch.setattr(condperc.cli.netlist, "load_run",
                        lambda path: condperc.ContactHistory(3, 3, boundary="periodic"))
    assert main(["netlist", "run.nc", "--t", "1", "-o", str(out)]) == 2
    assert "periodic" in capsys.readouterr().err
    assert main(["netlist", "run.nc", "-o", str(out)]) == 2
    assert "--t" in capsys.readouterr().err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_example_deck_from_the_command_line(capsys):
    from pathlib import Path

    deck = Path(__file__).resolve().parents[1] / "netlists" / "array5x5_t3.cir"
    expected = json.loads((deck.parent / "expected.json").read_text())["array5x5_t3.cir"]
    assert main(["solve", str(deck), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["conductance_S"] == pytest.approx(expected["conductance_S"], rel=1e-12)
    assert np.isclose(out["current_A"], expected["current_A"], rtol=1e-12)
