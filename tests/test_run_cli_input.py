"""``condperc run`` refuses bad input with exit 2, one line, and writes nothing."""

import pytest

from condperc.cli.main import main


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--runs", "0"], "--runs: expected a positive integer"),
        (["--runs", "many"], "--runs: expected a positive integer"),
        (["--set", "rowz=3"], "'rowz': unknown parameter"),
        (["--set", "rows=ten"], "rows: expected an integer"),
        (["--set", "radius=20 GPa"], "radius: '20 GPa' has the wrong dimension"),
        (["--set", "length_spread=2"], "length_spread: must lie in [0, 1)"),
        (["--set", "radius"], "--set: expected KEY=VALUE"),
        (["--set", "rows=3", "--set", "rows=4"], "--set: rows given twice"),
        (["--set", "boundary=periodic"], "boundary: a periodic array has no electrodes"),
        (["--preset", "steel"], "preset: unknown preset 'steel'"),
        (["--config", "absent.toml"], "absent.toml: no such parameter file"),
        (["--backend", "xyce"], "invalid choice"),
        (["--rng", "-1"], "--rng: expected a non-negative integer"),
        (["--times", "0:3:0.5"], "--times: etch times must be > 0"),
        (["--times", "1:x:1"], "expected etch times like 1,2,5.5 or 0.25:26:0.25, got 'x'"),
        (["--times", "1:3:0"], "start:stop:step needs step > 0"),
        (["--times", "1:3"], "expected start:stop:step, got '1:3'"),
        (["--times", "nan"], "expected finite etch times"),
        (["--times", "1:1e9:1e-3"], "more than 100000 etch times"),
        (["--times", "1,14"], "--times: 14 is beyond t_max = 13; add --set t_max=14"),
        (["--mechanics", "trust=1"], "--mechanics trust: not a mechanics option"),
        (["--mechanics", "sliding_trust=-1"], "--mechanics sliding_trust: must be a positive"),
        (["--mechanics", "max_iterations=lots"], "--mechanics max_iterations: must be an integer"),
        (["--mechanics", "kick"], "--mechanics: expected KEY=VALUE"),
        (["--mechanics", "sliding_bound_start=1.5"],
         "--mechanics sliding_bound_start: must be a number in [0, 1], got 1.5"),
        (["--mechanics", "pivot_regions=maybe"],
         "--mechanics pivot_regions: must be true or false, got 'maybe'"),
        (["--mechanics", "hessian_margin=-0.5"],
         "--mechanics hessian_margin: must be a non-negative number, got -0.5"),
        (["--mechanics", "settle_step=-1"],
         "--mechanics settle_step: must be a non-negative number, got -1.0"),
    ],
)
def test_bad_input(tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "result"
    try:
        status = main(["run", "--out", str(out), "--quiet", *argv])
    except SystemExit as exc:  # argparse usage errors
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err.strip()
    assert message in err
    assert len(err.splitlines()) == 1
    assert not out.exists()


def test_malformed_config_names_the_line(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("rows = 20\nradius = = 3\n")
    out = tmp_path / "result"
    assert main(["run", "--config", str(cfg), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "malformed TOML" in err and "line 2" in err
    assert not out.exists()


def test_output_folder_that_is_a_file(tmp_path, capsys):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    assert main(["run", "--out", str(target), "--quiet", "--runs", "1"]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err
    assert target.read_text() == "not a folder"


def test_traceback_switch_reraises(tmp_path):
    from condperc import ParameterError

    with pytest.raises(ParameterError):
        main(["--traceback", "run", "--set", "rowz=1", "--out", str(tmp_path / "x")])
