"""The command-line skeleton: help, version, errors, audit."""

import json
import subprocess
import sys

import pytest

import condperc
from condperc.cli.main import main


def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"condperc {condperc.__version__}"


def test_help_lists_commands(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert "audit" in out and "--traceback" in out


def test_no_command_is_a_usage_error(capsys):
    assert main([]) == 2


def test_unknown_command_exits_2_in_one_line(capsys):
    with pytest.raises(SystemExit) as info:
        main(["frobnicate"])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "invalid choice" in err and len(err.splitlines()) == 1


def test_audit_json_keys_and_values(capsys):
    assert main(["audit", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    # docs/model.md, "The paper audit": 44 pN printed, 4.42 pN from Eq. 6; 19 nm printed,
    # 18.8 nm recomputed; L* = 213 nm for the paper preset.
    assert data["paper_tip_force_N"] == 44e-12
    assert data["tip_force_N"] == pytest.approx(4.42e-12, rel=1e-3)
    assert data["paper_deflection_m"] == 19e-9
    assert data["deflection_m"] == pytest.approx(18.8e-9, rel=2e-3)
    assert data["snap_in_length_m"] == pytest.approx(213e-9, rel=2e-3)
    assert data["snap_in_length_gold_m"] == pytest.approx(535e-9, rel=2e-3)
    assert data["paper_youngs_modulus_Pa"] / data["youngs_modulus_Pa"] == pytest.approx(1e-3)
    # paper's scaling relations from its own beta = 2.1, gamma = 0.57 (paper Eq. 14)
    assert data["Delta"] == pytest.approx(2.67)
    assert data["alpha"] == pytest.approx(-2.77)


def test_audit_table(capsys):
    assert main(["audit"]) == 0
    out = capsys.readouterr().out
    assert "44 pN" in out and "4.42 pN" in out and "213 nm" in out


def test_console_entry_point_runs_as_module():
    res = subprocess.run([sys.executable, "-m", "condperc", "audit", "--json"],
                         capture_output=True, text=True, check=True)
    assert "tip_force_N" in json.loads(res.stdout)


def test_library_argument_names_become_the_commands_flags():
    # the library names its arguments; the CLI says its flags for the same things
    import argparse

    from condperc.cli.main import as_flags

    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int)
    parser.add_argument("--max-memory")
    parser.add_argument("--force", action="store_true")
    parser.add_argument("--run", type=int)
    message = ("out: holds 3 runs; runs=2 would replace them (pass force=True, or raise "
               "with max_memory=...); t_max=13 stays")
    assert as_flags(message, parser) == (
        "out: holds 3 runs; --runs 2 would replace them (pass --force, or raise "
        "with --max-memory ...); t_max=13 stays")
    assert as_flags("run: must be a non-negative run index", parser) == (
        "--run: must be a non-negative run index")
    assert as_flags("run: no such file", parser, leading=False) == "run: no such file"
