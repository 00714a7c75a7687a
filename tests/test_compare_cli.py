"""``condperc compare``: fit or predict against a result folder; every bad input exits 2."""

import json

import numpy as np
import pandas as pd
import pytest
from _lab import model_folder

from condperc import labdata
from condperc.cli.main import main

# True scales of the synthetic lab curve: 90 s per etch-time unit, the etch
# starting 2 min into the recording, lab current 0.4x the model's.
TRUE = np.array([90.0, 120.0, 0.4])
TIMES = np.linspace(0.0, 1500.0, 200)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A result folder as `condperc run --out DIR` writes it (summary.csv, runs.nc,
    params.toml), with made-up currents: run k is f(t) (1 + 0.3 q_k), q symmetric
    about 0, so the ensemble mean is exactly f."""
    return model_folder(tmp_path_factory.mktemp("run"))


@pytest.fixture(scope="module")
def lab_csv(run_dir, tmp_path_factory):
    model = labdata.ModelCurve.from_folder(run_dir)
    curve = labdata.synthetic_curve(model, time_scale_s=TRUE[0], time_offset_s=TRUE[1],
                                    current_scale=TRUE[2], times_s=TIMES,
                                    noise_A=0.01 * TRUE[2] * 1e-3, rng=3)
    path = tmp_path_factory.mktemp("lab") / "lab.csv"
    return labdata.write_curve(curve, path, time_unit="min", current_unit="nA")


def test_compare_json_recovers_scales_and_writes_figures(run_dir, lab_csv, tmp_path, capsys,
                                                         full_figures):
    out = tmp_path / "cmp"
    assert main(["compare", str(lab_csv), "--run", str(run_dir), "--json",
                 "--out", str(out)]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)  # exactly one JSON object on stdout
    for key in ("time_scale_s", "time_scale_s_err", "time_offset_s", "time_offset_s_err",
                "current_scale", "current_scale_err", "r_squared", "n_points",
                "outside_band"):
        assert key in data
    est = np.array([data["time_scale_s"], data["time_offset_s"], data["current_scale"]])
    err = np.array([data["time_scale_s_err"], data["time_offset_s_err"],
                    data["current_scale_err"]])
    assert np.all(np.abs(est - TRUE) < 3 * err), (est, err)
    assert data["n_points"] == TIMES.size and data["band"] == "10-90 % of runs"
    assert data["r_squared"] > 0.99  # 1 % noise on a curve that spans its full rise
    for name in ("overlay.png", "residuals.png"):
        assert (out / name).stat().st_size > 20_000
    assert json.loads((out / "compare.json").read_text()) == data


def test_compare_default_out_and_table(run_dir, lab_csv, capsys):
    assert main(["compare", str(lab_csv), "--run", str(run_dir)]) == 0
    out = capsys.readouterr().out
    assert "tau (s per etch-time unit)" in out and "SYNTHETIC" in out
    assert (run_dir / "compare" / "overlay.png").exists()


def test_compare_etch_rate_fixes_tau_and_fits_the_amplitude(run_dir, lab_csv, tmp_path,
                                                            capsys):
    # tau = v0 / rate: the paper preset's v0 = 50 nm at 50/90 nm/s is the true 90 s,
    # to rounding; t0 and a are still fitted and must come back within 3 sigma.
    rate = 50.0 / 90.0
    assert main(["compare", str(lab_csv), "--run", str(run_dir), "--json", "--etch-rate",
                 repr(rate), "--out", str(tmp_path / "p")]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["time_scale_s"] == pytest.approx(90.0, rel=1e-12)
    assert data["time_scale_s_err"] is None and data["fixed"] == ["time_scale_s"]
    assert data["fitted"] is True and data["ok"] is True
    assert abs(data["time_offset_s"] - TRUE[1]) < 3 * data["time_offset_s_err"]
    assert abs(data["current_scale"] - TRUE[2]) < 3 * data["current_scale_err"]
    # a = 0.4 at the model's own bias (no voltage column): 0.4 "parallel arrays"
    assert data["parallel_arrays"] == data["current_scale"]
    assert data["model_rows"] == 20 and data["model_cols"] == 20  # paper preset
    # the table says what tau is and what a means for a sample
    assert main(["compare", str(lab_csv), "--run", str(run_dir), "--etch-rate", repr(rate),
                 "--out", str(tmp_path / "p")]) == 0
    out = capsys.readouterr().out
    assert "(fixed: v0 / etch rate = 50 nm / 0.555556 nm/s)" in out
    assert "20 x 20 arrays in parallel" in out
    assert "1 etch-time unit = v0 = 50 nm of exposed wire = 90 s in the lab" in out


def test_compare_column_overrides(run_dir, tmp_path, capsys):
    lab = tmp_path / "odd.tsv"
    model = labdata.ModelCurve.from_folder(run_dir)
    curve = labdata.synthetic_curve(model, time_scale_s=TRUE[0], time_offset_s=TRUE[1],
                                    current_scale=TRUE[2], times_s=TIMES, noise_A=4e-6, rng=1)
    labdata.write_curve(curve, lab, time_unit="s", current_unit="uA", delimiter="\t",
                        time_name="clock", current_name="I_smu")
    out = tmp_path / "o"
    assert main(["compare", str(lab), "--run", str(run_dir), "--out", str(out)]) == 2
    assert "no current column" in capsys.readouterr().err
    assert not out.exists()
    assert main(["compare", str(lab), "--run", str(run_dir), "--json", "--out", str(out),
                 "--time-col", "clock", "--current-col", "I_smu"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["lab_columns"] == ["clock (s)", "I_smu (uA)"]
    assert abs(data["time_scale_s"] - TRUE[0]) < 3 * data["time_scale_s_err"]


BAD = {
    "no current column": ("time (s),voltage (V)\n" + "".join(f"{k},0.1\n" for k in range(8)),
                          "no current column"),
    "non-numeric cell": ("time (s),current (A)\n0,0\n1,1\n2,x1\n3,3\n4,4\n5,5\n",
                         "line 4 (data row 3): non-numeric current cell 'x1'"),
    "unknown unit": ("time (s),current (bogons)\n" + "".join(f"{k},{k}\n" for k in range(8)),
                     "unknown unit 'bogons'"),
    "wrong dimension": ("time (s),current (ohm)\n" + "".join(f"{k},{k}\n" for k in range(8)),
                        "which is not a current"),
    "empty file": ("", "empty file"),
    "too few points": ("time (s),current (A)\n0,0\n1,1\n2,2\n", "only 3 valid points"),
    "flat curve": ("time (s),current (A)\n" + "".join(
        f"{k},{1e-9 * (1 + 0.01 * ((-1) ** k))}\n" for k in range(50)), "never rises clearly"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_exits_2_one_line_nothing_written(run_dir, tmp_path, capsys, case):
    text, message = BAD[case]
    lab = tmp_path / "bad.csv"
    lab.write_text(text)
    out = tmp_path / "out"
    assert main(["compare", str(lab), "--run", str(run_dir), "--json", "--out", str(out)]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert err.startswith("condperc compare: error:")
    assert captured.out == ""
    assert not out.exists()


def test_missing_files_exit_2(run_dir, lab_csv, tmp_path, capsys):
    out = tmp_path / "out"
    for argv, message in (
        ([str(tmp_path / "absent.csv"), "--run", str(run_dir)], "no such file"),
        ([str(lab_csv), "--run", str(tmp_path / "norun")], "no such result folder"),
        ([str(lab_csv), "--run", str(tmp_path)], "summary.csv: no such file"),
    ):
        assert main(["compare", *argv, "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and message in err, err
        assert not out.exists()


def test_time_offset_is_held_fixed(run_dir, lab_csv, tmp_path, capsys):
    assert main(["compare", str(lab_csv), "--run", str(run_dir), "--time-offset",
                 "120", "--json", "--out", str(tmp_path / "o")]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["time_offset_s"] == TRUE[1] and data["fixed"] == ["time_offset_s"]
    assert abs(data["time_scale_s"] - TRUE[0]) < 3 * data["time_scale_s_err"]
    assert abs(data["current_scale"] - TRUE[2]) < 3 * data["current_scale_err"]


def test_band_choice(run_dir, lab_csv, tmp_path, capsys):
    assert main(["compare", str(lab_csv), "--run", str(run_dir), "--json", "--band", "std",
                 "--out", str(tmp_path / "o")]) == 0
    assert json.loads(capsys.readouterr().out)["band"] == "mean ± 1 std"


@pytest.mark.parametrize("rate", ["0", "-1", "fast"])
def test_bad_etch_rate_is_a_usage_error(run_dir, lab_csv, tmp_path, capsys, rate):
    with pytest.raises(SystemExit) as info:
        main(["compare", str(lab_csv), "--run", str(run_dir), "--etch-rate", rate,
              "--out", str(tmp_path / "out")])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--etch-rate" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_run_then_compare_end_to_end(tmp_path, capsys, full_figures):
    # The real pipeline: `condperc run` (mechanics, percolation, circuits) writes a
    # folder; a SYNTHETIC lab curve is made from that folder's model curve (the
    # snapshots: 3 runs are too few for `--model-times finest` to re-solve) with known
    # scales; `condperc compare` must recover them within 3 sigma.  A 6 x 6 array
    # with a free boundary etched to t = 20: seed 2 has runs that conduct (checked).
    run = tmp_path / "run"
    # (wire resistance off, as when the test was written)
    assert main(["run", "--set", "contact_model=welded", "--set", "wire_resistance=false",
                 "--set", "rows=6", "--set", "cols=6", "--set", "boundary=free",
                 "--set", "t_max=20", "--runs", "3", "--rng", "2", "--out", str(run),
                 "--no-figures", "--quiet"]) == 0
    capsys.readouterr()
    model = labdata.ModelCurve.from_folder(run)
    assert model.mean_A.max() > 0 and model.band == "10-90 % of runs"
    truth = np.array([30.0, 45.0, 1.5])
    t = np.arange(0.0, 45.0 + 30.0 * 20 + 60.0, 3.0)
    curve = labdata.synthetic_curve(model, time_scale_s=truth[0], time_offset_s=truth[1],
                                    current_scale=truth[2], times_s=t,
                                    noise_A=0.01 * truth[2] * model.mean_A.max(), rng=9)
    lab = labdata.write_curve(curve, tmp_path / "lab.csv", time_unit="s", current_unit="uA")
    assert main(["compare", str(lab), "--run", str(run), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    est = np.array([data["time_scale_s"], data["time_offset_s"], data["current_scale"]])
    err = np.array([data["time_scale_s_err"], data["time_offset_s_err"],
                    data["current_scale_err"]])
    assert np.all(np.abs(est - truth) < 3 * err), (est, err)
    assert (run / "compare" / "overlay.png").stat().st_size > 20_000
    # --etch-rate: tau = v0 / rate with v0 = 50 nm (paper preset) at 2 nm/s = 25 s
    assert main(["compare", str(lab), "--run", str(run), "--json", "--etch-rate", "2"]) == 0
    assert json.loads(capsys.readouterr().out)["time_scale_s"] == pytest.approx(25.0)


def test_model_that_never_conducts_exits_2(lab_csv, tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    t = np.arange(1.0, 14.0)
    pd.DataFrame({"t": t, "current_mean_A": 0 * t, "current_std_A": 0 * t,
                  "runs": 5}).to_csv(run / "summary.csv", index=False)
    assert main(["compare", str(lab_csv), "--run", str(run)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no run conducts" in err
    assert not (run / "compare").exists()
