"""``condperc sweep``: one experiment per grid point, on the same engine."""

import pandas as pd
import pytest

from condperc.cli.main import main

BASE = ["--set", "rows=6,7", "--set", "cols=4", "--runs", "2", "--rng", "3", "--quiet"]


def test_sweep_writes_a_folder_per_point_and_the_combined_table(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", *BASE, "--out", str(out)]) == 0
    folders = sorted(p.name for p in out.iterdir() if p.is_dir())
    assert folders == ["point-000_rows=6_cols=4", "point-001_rows=7_cols=4"]
    table = pd.read_csv(out / "sweep.csv")
    assert sorted(table["point"].unique()) == [0, 1]
    assert set(table["rows"]) == {6, 7} and set(table["cols"]) == {4}
    # each point's rows are its own experiment's summary
    point = pd.read_csv(out / folders[1] / "summary.csv")
    mine = table[table["point"] == 1].reset_index(drop=True)
    pd.testing.assert_series_equal(mine["p_contact"], point["p_contact"], check_names=False)
    assert "2 points x 2 runs" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["--set", "rows=6,ten"], "rows: expected an integer, got 'ten'"),
    (["--set", "rowz=6,7"], "'rowz': unknown parameter"),
    (["--set", "rows=6,,7"], "rows: empty value"),
    (["--set", "rows"], "--set: expected KEY=V1,V2"),
    (["--set", "radius=20 nm,3 s"], "radius: '3 s' has the wrong dimension"),
    (["--set", "rows=6", "--runs", "0"], "--runs: expected a positive integer"),
    (["--set", "rows=6", "--config", "absent.toml"], "no such parameter file"),
])
def test_bad_input_writes_nothing(tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "sweep"
    try:
        status = main(["sweep", "--out", str(out), "--quiet", *argv])
    except SystemExit as exc:
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()
