"""Bounded inputs: estimates refused above limits, physical ranges, echoes."""

from __future__ import annotations

import logging

import pytest

import condperc
from condperc.cli.main import main
from condperc.experiment._budget import MAX_MEMORY, check_budget, estimate, parse_bytes


def _status(argv):
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def _one_line(capsys):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def test_estimate_matches_the_measured_million_wire_etch():
    # BENCHMARKS.md: the 1000 x 1000 etch (13 snapshots, 260 steps) peaked at 2.16 GB
    b = estimate(condperc.preset("paper", rows=1000, cols=1000), 1, 13)
    assert b.memory == pytest.approx(2.16e9, rel=0.2)
    assert b.steps == 260 and b.wire_steps == 2.6e8


@pytest.mark.parametrize("argv, message", [
    # the issue: 74.5 GiB for one double per wire was allocated; the whole etch needs more
    (["--set", "rows=100000", "--set", "cols=100000"], "needs ~18.3 TiB"),
    (["--set", "dt=1e-12"], "t_max / dt = 1.3e+13 etch steps per run; limit 1e+06"),
    (["--set", "t_max=1e6"], "t_max / dt = 2e+07 etch steps per run"),
    (["--runs", "10000000"], "10000000 runs); limit 16 GiB; raise with --max-memory"),
    (["--set", "rows=4", "--max-memory", "10KB"], "limit 9.77 KiB"),
    (["--set", "radius=1e-300"], "radius: must lie in [1e-10, 1e-05]"),
    (["--max-memory", "lots"], "--max-memory: expected a size such as 16GiB"),
])
def test_limits_are_refused_before_anything_runs(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert _status(["run", *argv, "--quiet", "--out", str(out)]) == 2
    assert message in _one_line(capsys)
    assert not out.exists()


def test_one_double_per_wire_is_a_lower_bound():
    p = condperc.preset("paper", rows=100_000, cols=100_000)
    assert estimate(p, 1, 13).memory > 8 * 1e10  # 74.5 GiB, the allocation
    p = condperc.preset("paper", rows=30_000, cols=30_000)
    with pytest.raises(condperc.CondpercError, match=r"raise with max_memory=\.\.\."):
        check_budget(p, 1, 13)
    check_budget(p, 1, 13, max_memory=100 * 2**40)  # a raised limit is honoured


def test_sweep_points_are_checked_before_any_is_run(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert _status(["sweep", "--set", "rows=4,100000", "--set", "cols=100000", "--runs", "1",
                    "--quiet", "--out", str(out)]) == 2
    assert "needs ~" in _one_line(capsys)
    assert not out.exists()


@pytest.mark.parametrize("text, size", [
    ("16GiB", 16 * 2**30), ("16 GiB", 16 * 2**30), ("32G", 32 * 2**30), ("500MB", 5e8),
    ("1.5e9", 1.5e9), ("2KiB", 2048),
])
def test_memory_sizes(text, size):
    assert parse_bytes(text) == size


def test_default_memory_limit_is_16_gib():
    assert MAX_MEMORY == 16 * 2**30


@pytest.mark.slow
def test_workers_above_the_cores_are_capped_with_a_note(tmp_path, caplog, monkeypatch):
    import os

    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    p = condperc.preset("paper", rows=4, cols=4, t_max=2)
    with caplog.at_level(logging.WARNING, logger="condperc"):
        res = condperc.run_experiment(p, runs=2, rng=1, workers=1000, progress=False)
    (record,) = caplog.records
    assert record.getMessage() == "workers: 1000 is more than the 2 cores of this machine; using 2"
    serial = condperc.run_experiment(p, runs=2, rng=1, progress=False)
    assert res.summary.equals(serial.summary)


def test_config_that_is_not_a_small_file_is_refused(tmp_path, capsys):
    # the issue: --config /dev/zero read 6.9 GB
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * (2 << 20) + "\n")
    for config, message in (("/dev/zero", "not a regular file"), (str(big), "bytes; a parameter "
                                                                             "file is a few kB")):
        assert _status(["run", "--config", config, "--quiet", "--out", str(tmp_path / "o")]) == 2
        assert message in _one_line(capsys)


def test_echoed_input_is_cut_and_escaped(tmp_path, capsys):
    # the issue: a 50 MB bad number was echoed whole; escapes would reach the terminal
    assert _status(["run", "--set", "rows=" + "9" * 100_000, "--out", str(tmp_path / "o")]) == 2
    err = _one_line(capsys)
    assert len(err) < 600 and "characters]..." in err
    assert _status(["run", "--set", "material=\x1b[2J\x07", "--preset", "gold",
                    "--out", str(tmp_path / "o")]) == 2
    err = _one_line(capsys)
    assert "\x1b" not in err and "\x07" not in err and "\\x1b[2J\\x07" in err
