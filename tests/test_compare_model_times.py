"""``condperc compare`` on the finest times a run has, and the run's etch rate in seconds."""

import json

import numpy as np
import pandas as pd
import pytest

from condperc import ParameterError, labdata, preset, save_params
from condperc.cli.main import main

# True scales of the SYNTHETIC lab curve made from the re-solved model.
TRUE = np.array([30.0, 45.0, 1.5])


@pytest.fixture(scope="module")
def real_run(tmp_path_factory):
    # A 5 x 5 array with a free boundary etched to t = 20: seed 2 has runs that conduct
    # from t = 10 on (checked); 3 runs, snapshots at t = 1, 2, ..., 20, dt = 0.05.
    # Wire resistance off: with it G changes between contacts, and the staircase
    # test below counts the levels of the mean over contacts alone.
    out = tmp_path_factory.mktemp("real") / "run"
    assert main(["run", "--set", "contact_model=welded", "--set", "wire_resistance=false",
                 "--set", "rows=5", "--set", "cols=5", "--set", "boundary=free",
                 "--set", "t_max=20", "--runs", "3", "--rng", "2", "--out", str(out),
                 "--no-figures", "--quiet"]) == 0
    return out


def test_steps_reproduce_the_snapshots_and_fill_in_between(real_run, capsys):
    capsys.readouterr()
    snap = labdata.ModelCurve.from_folder(real_run)
    steps = labdata.ModelCurve.from_folder(real_run, times="steps")
    # every etch step k dt, k = 1..400, and the snapshots among them
    np.testing.assert_allclose(steps.t, 0.05 * np.arange(1, 401), rtol=1e-12)
    assert steps.runs == 3 and steps.band == "10-90 % of runs" and steps.rows == 5
    # at the snapshots the re-solved runs are what the experiment wrote (summary.csv
    # keeps 10 significant digits)
    at = np.searchsorted(steps.t, snap.t)
    np.testing.assert_allclose(steps.t[at], snap.t, rtol=1e-12)
    np.testing.assert_allclose(steps.mean_A[at], snap.mean_A, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(steps.low_A[at], snap.low_A, rtol=1e-9, atol=1e-15)
    # contacts are permanent, so G never falls (Rayleigh): zero at the last zero snapshot
    # means zero at every step before it, and the onset found to the step lies between
    # that snapshot and the first conducting one
    assert np.all(steps.mean_A[steps.t <= snap.onset] == 0)
    assert snap.onset <= steps.onset < snap.onset + 1
    chosen = labdata.ModelCurve.from_folder(real_run, times=[5.0, 10.5, 20.0])
    np.testing.assert_array_equal(chosen.t, [5.0, 10.5, 20.0])
    assert chosen.mean_A[1] == steps.mean_A[np.searchsorted(steps.t, 10.5)]
    with pytest.raises(ParameterError, match="strictly increasing"):
        labdata.ModelCurve.from_folder(real_run, times=[3.0, 2.0])


def test_compare_uses_the_finest_times(real_run, tmp_path, capsys):
    model = labdata.ModelCurve.from_folder(real_run, times="steps")
    t = np.arange(0.0, 45.0 + 30.0 * 20 + 60.0, 3.0)
    curve = labdata.synthetic_curve(model, time_scale_s=TRUE[0], time_offset_s=TRUE[1],
                                    current_scale=TRUE[2], times_s=t,
                                    noise_A=0.01 * TRUE[2] * model.mean_A.max(), rng=9)
    lab = labdata.write_curve(curve, tmp_path / "lab.csv", time_unit="s", current_unit="uA")
    assert main(["compare", str(lab), "--run", str(real_run), "--json", "--no-figures",
                 "--model-times", "steps", "--out", str(tmp_path / "o")]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["model_times"] == 400
    est = np.array([data["time_scale_s"], data["time_offset_s"], data["current_scale"]])
    err = np.array([data["time_scale_s_err"], data["time_offset_s_err"],
                    data["current_scale_err"]])
    assert np.all(np.abs(est - TRUE) < 3 * err), (est, err)
    assert main(["compare", str(lab), "--run", str(real_run), "--json", "--no-figures",
                 "--model-times", "snapshots", "--out", str(tmp_path / "o")]) == 0
    assert json.loads(capsys.readouterr().out)["model_times"] == 20
    # the default takes the steps only when their mean is finer than a few-run
    # staircase: these 3 runs give 4 values (0 and three plateaus), so it says so and
    # fits on the 20 snapshots
    assert np.unique(model.mean_A).size < 10
    assert main(["compare", str(lab), "--run", str(real_run), "--no-figures",
                 "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "note: model: the mean of 3 runs takes only" in out
    assert "model: 3 runs at 20 etch times" in out


def test_steps_need_the_contact_histories(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    t = np.arange(1.0, 14.0)
    pd.DataFrame({"t": t, "current_mean_A": 1e-3 * np.maximum(t - 4, 0), "current_std_A": 0 * t,
                  "runs": 5}).to_csv(run / "summary.csv", index=False)
    lab = tmp_path / "lab.csv"
    lab.write_text("time (s),current (A)\n" + "".join(f"{k},{k}\n" for k in range(8)))
    out = tmp_path / "out"
    assert main(["compare", str(lab), "--run", str(run), "--model-times", "steps",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no contact histories" in err
    assert not out.exists()


def test_the_runs_etch_rate_gives_seconds(tmp_path, capsys):
    # made-up folder, paper preset at 0.5 nm/s: 1 t = v0 / rate = 50 nm / 0.5 nm/s = 100 s
    run = tmp_path / "run"
    run.mkdir()
    t = np.arange(1.0, 14.0)
    x = np.maximum(t - 4.0, 0.0) / 3.0
    mean = 1e-3 * x**2 / (1 + x**2)
    pd.DataFrame({"t": t, "current_mean_A": mean, "current_std_A": 0.3 * mean,
                  "runs": 5}).to_csv(run / "summary.csv", index=False)
    save_params(preset("paper", etch_rate="0.5 nm/s"), run / "params.toml")
    model = labdata.ModelCurve.from_folder(run)
    assert model.etch_rate == pytest.approx(5e-10, rel=1e-15)
    curve = labdata.synthetic_curve(model, time_scale_s=100.0, time_offset_s=0.0,
                                    times_s=np.linspace(0, 1500, 150), noise_A=1e-6, rng=4)
    lab = labdata.write_curve(curve, tmp_path / "lab.csv")
    assert main(["compare", str(lab), "--run", str(run), "--no-figures",
                 "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    # demo shape: the onset is the last zero snapshot, t = 4 = 200 nm = 400 s into the etch
    assert "model onset t = 4 = 200 nm" in out
    assert "the run's etch_rate 0.5 nm/s makes 1 t = 100 s, so the onset 400 s into" in out
    record = json.loads((tmp_path / "o" / "compare.json").read_text())
    assert record["model_seconds_per_t"] == pytest.approx(100.0, rel=1e-12)
