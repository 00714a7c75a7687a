"""``condperc run`` end to end, and a SIGKILL in the middle of an ensemble."""

import os
import signal
import subprocess
import sys
import time

import pytest
import xarray as xr

import condperc as cp
from condperc.cli.main import main

SETTINGS = ["--set", "rows=8", "--set", "cols=5", "--set", "boundary=free",
            "--set", "t_max=16", "--rng", "3"]
# welded contacts: the kill and the resume are about the run files, which are the same
# in both contact models, and a welded etch takes a fifth of the time
KILLED = ["--set", "rows=5", "--set", "cols=5", "--set", "boundary=free", "--set", "t_max=20",
          "--set", "dt=0.1", "--set", "contact_model=welded", "--rng", "11"]


def test_run_prints_the_table_and_paths(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", *SETTINGS, "--runs", "2", "--out", str(out), "--quiet",
                 "--no-figures"]) == 0
    text = capsys.readouterr().out
    assert "2 runs of a 8x5 array" in text
    assert "P_span" in text and "G mean" in text and "G_sheet" in text
    assert str(out / "summary.csv") in text
    assert (out / "runs.nc").exists() and not (out / "figures" / "p_span.png").exists()


@pytest.mark.slow
def test_sigkill_then_resume_gives_the_uninterrupted_files(tmp_path):
    # 4 runs of a 5 x 5 free array to t = 20 (steps of 0.1, G > 0 by the end): killed
    # once 2 are checkpointed, in the etch of the third
    reference = tmp_path / "reference"
    assert main(["run", *KILLED, "--runs", "4", "--out", str(reference), "--quiet",
                 "--no-figures"]) == 0

    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "condperc", "run", *KILLED, "--runs", "4", "--out",
           str(out), "--quiet", "--no-figures"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    # kill it once two runs are checkpointed and before it finishes
    while time.monotonic() < deadline and proc.poll() is None:
        done = list((out / "runs").glob("run-*.npz")) if (out / "runs").exists() else []
        if len(done) >= 2:
            os.kill(proc.pid, signal.SIGKILL)
            break
        time.sleep(0.05)
    proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL, "the ensemble finished before it could be killed"
    assert not (out / "runs.nc").exists()

    assert main(["run", *KILLED, "--runs", "4", "--out", str(out), "--quiet",
                 "--no-figures"]) == 0
    with xr.open_dataset(reference / "runs.nc") as a, xr.open_dataset(out / "runs.nc") as b:
        xr.testing.assert_identical(a.load(), b.load())
    assert (reference / "summary.csv").read_bytes() == (out / "summary.csv").read_bytes()
    assert not list(out.rglob(".*.tmp*"))


def test_times_choose_the_snapshots(tmp_path, capsys):
    # a slice with its stop included, merged with a list; 4 x 4 to t = 3.25, one run
    import pandas as pd

    out = tmp_path / "out"
    argv = ["run", "--set", "rows=4", "--set", "cols=4", "--set", "t_max=3.25", "--runs", "1",
            "--quiet", "--no-figures", "--out", str(out)]
    assert main([*argv, "--times", "0.5:3:0.5,3.25,1"]) == 0
    want = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.25]
    assert list(pd.read_csv(out / "summary.csv")["t"]) == want
    with xr.open_dataset(out / "runs.nc") as ds:
        assert list(ds["t"].values) == want
    capsys.readouterr()
    assert main([*argv, "--times", "1:3:1"]) == 2  # the folder holds other times
    assert "times differs" in capsys.readouterr().err


def test_a_known_etch_rate_puts_seconds_beside_t(tmp_path, capsys):
    # paper preset: v0 = 50 nm, so at 0.5 nm/s one etch-time unit lasts 100 s
    import pandas as pd

    from condperc.plotting._style import time_label

    out = tmp_path / "out"
    argv = ["run", "--set", "rows=4", "--set", "cols=4", "--set", "t_max=3", "--runs", "1",
            "--quiet", "--no-figures", "--out", str(out)]
    assert main([*argv, "--set", "etch_rate=0.5 nm/s"]) == 0
    printed = capsys.readouterr().out
    assert "time (s)" in printed.splitlines()[1]
    assert [line.split()[:2] for line in printed.splitlines()[2:5]] == [
        ["1", "100"], ["2", "200"], ["3", "300"]]
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary["time_s"]) == pytest.approx([100.0, 200.0, 300.0], rel=1e-12)
    assert list(summary["exposed_length_nm"]) == pytest.approx([50.0, 100.0, 150.0], rel=1e-12)
    with xr.open_dataset(out / "runs.nc") as ds:
        assert ds["time"].attrs["units"] == "s" and ds["time"].dims == ("t",)
        assert list(ds["time"].values) == pytest.approx([100.0, 200.0, 300.0], rel=1e-12)
        assert ds["exposed_length"].attrs["units"] == "m"
        assert list(ds["exposed_length"].values) == pytest.approx([5e-8, 1e-7, 1.5e-7])
    params = cp.load_params(out / "params.toml")
    assert time_label(params) == ("etch time t (unit: v₀ = 50 nm of exposed length = 100 s "
                                  "at 0.5 nm/s)")
    # without a rate: no seconds anywhere, the exposed length still
    assert main([*argv[:-1], str(tmp_path / "norate")]) == 0
    assert "time (s)" not in capsys.readouterr().out
    summary = pd.read_csv(tmp_path / "norate" / "summary.csv")
    assert "time_s" not in summary and list(summary["exposed_length_nm"]) == pytest.approx(
        [50.0, 100.0, 150.0])
    with xr.open_dataset(tmp_path / "norate" / "runs.nc") as ds:
        assert "time" not in ds.coords
