"""Output folders keep what they hold: fewer runs, foreign files, links."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from condperc.cli.main import main

SMALL = ["--set", "rows=4", "--set", "cols=4", "--set", "t_max=2", "--quiet"]


def _run(out, runs, *extra):
    return main(["run", *SMALL, "--no-figures", "--runs", str(runs), "--out", str(out), *extra])


def _snapshot(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def _one_line(capsys):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    return err


def test_fewer_runs_than_stored_is_refused_unless_forced(tmp_path, capsys):
    out = tmp_path / "out"
    assert _run(out, 3) == 0
    before = _snapshot(out)
    assert _run(out, 2) == 2
    err = _one_line(capsys)
    assert "holds an experiment of 3 runs (3 finished)" in err and "--force" in err
    assert _snapshot(out) == before  # nothing rewritten
    assert _run(out, 2, "--force") == 0
    assert set(pd.read_csv(out / "summary.csv")["runs"]) == {2}
    assert json.loads((out / "manifest.json").read_text())["runs"] == 2
    assert (out / "runs" / "run-00002.npz").exists()  # kept for a later resume
    assert _run(out, 3) == 0  # more runs: resumes, no --force needed
    assert set(pd.read_csv(out / "summary.csv")["runs"]) == {3}


def _sweep(out, *extra):
    return main(["sweep", "--set", "rows=4", "--set", "cols=4", "--set", "t_max=2",
                 "--runs", "1", "--quiet", "--out", str(out), *extra])


def test_sweep_keeps_a_users_own_sweep_csv(tmp_path, capsys):
    out = tmp_path / "V"
    out.mkdir()
    (out / "sweep.csv").write_text("my own table\n")
    assert _sweep(out) == 2
    assert "is not empty and is not a condperc sweep folder" in _one_line(capsys)
    assert (out / "sweep.csv").read_text() == "my own table\n"
    assert sorted(p.name for p in out.iterdir()) == ["sweep.csv"]


def test_sweep_folder_resumes_and_refuses_another_sweep(tmp_path, capsys):
    out = tmp_path / "V"
    assert _sweep(out) == 0
    table = (out / "sweep.csv").read_bytes()
    assert _sweep(out) == 0  # the same sweep again: resumed, same table
    assert (out / "sweep.csv").read_bytes() == table
    capsys.readouterr()
    assert _sweep(out, "--set", "length_spread=0.1") == 2
    assert "holds a sweep with other settings" in _one_line(capsys)
    assert (out / "sweep.csv").read_bytes() == table


@pytest.mark.parametrize("name", ["contacts", "runs", "figures", "summary.csv"])
def test_no_link_inside_the_output_folder_is_followed(tmp_path, capsys, name):
    out = tmp_path / "out"
    assert _run(out, 1) == 0
    outside = tmp_path / "elsewhere"
    victim = out / name
    if victim.is_dir():
        victim.rename(outside)
    else:
        outside.mkdir()
        victim.rename(outside / name)
        outside = outside / name
    victim.symlink_to(outside)
    before = _snapshot(tmp_path / "elsewhere")
    assert _run(out, 2) == 2
    err = _one_line(capsys)
    assert f"{name}: is a symbolic link" in err
    assert _snapshot(tmp_path / "elsewhere") == before


def test_sweep_point_folder_link_is_refused(tmp_path, capsys):
    out = tmp_path / "V"
    assert _sweep(out) == 0
    (point,) = [p for p in out.iterdir() if p.is_dir()]
    point.rename(tmp_path / "moved")
    point.symlink_to(tmp_path / "moved")
    before = _snapshot(tmp_path / "moved")
    assert _sweep(out, "--runs", "2") == 2
    assert "is a symbolic link" in _one_line(capsys)
    assert _snapshot(tmp_path / "moved") == before


HOLDER = """
import fcntl, os, sys
fd = os.open(sys.argv[1], os.O_RDWR | os.O_CREAT, 0o666)
fcntl.flock(fd, fcntl.LOCK_EX)
os.ftruncate(fd, 0)
os.write(fd, f"{os.getpid()}\\n".encode())
print("locked", flush=True)
sys.stdin.read()
"""


@pytest.fixture
def holder(tmp_path):
    """A process holding the lock of tmp_path / "out" until the test ends."""
    import subprocess
    import sys

    folder = tmp_path / "out"
    folder.mkdir()
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, str(folder / ".lock")],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "locked"
    yield folder, proc
    if not proc.stdin.closed:
        proc.stdin.close()
    proc.wait(timeout=30)
    proc.stdout.close()


@pytest.mark.parametrize("command", ["run", "sweep"])
def test_a_locked_folder_is_refused_naming_the_holder(holder, capsys, command):
    folder, proc = holder
    live = folder / ".summary.csv.99999.0badcafe.tmp.csv"  # the holder's file being written
    live.write_text("half")
    argv = (["run", *SMALL, "--no-figures", "--runs", "1"] if command == "run" else
            ["sweep", "--set", "rows=4", "--set", "cols=4", "--set", "t_max=2", "--runs", "1",
             "--quiet"])
    assert main([*argv, "--out", str(folder)]) == 2
    err = _one_line(capsys)
    assert f"in use by another condperc process (pid {proc.pid})" in err
    assert live.read_text() == "half"  # not cleaned away under a live holder
    assert sorted(p.name for p in folder.iterdir()) == [".lock", live.name]
    proc.stdin.close()
    proc.wait(timeout=30)
    assert main([*argv, "--out", str(folder)]) == 0  # the holder ended: its file is stale
    assert not live.exists()


@pytest.mark.slow
def test_two_processes_on_one_folder(tmp_path, capsys):
    # the issue: a second process started 7 s later deleted the first's temporary file
    # (the first crashed), and --runs 20 beside --runs 10 left a manifest of 10 beside
    # a summary of 20; here --runs 6 beside --runs 3 (the first's six welded
    # etches, about a second, hold the folder long past the second's refusal, which
    # takes milliseconds once the lock is seen)
    import subprocess
    import sys
    import time

    folder = tmp_path / "out"
    args = ["run", "--set", "rows=5", "--set", "cols=5", "--set", "boundary=free",
            "--set", "t_max=20", "--set", "contact_model=welded", "--quiet", "--no-figures"]
    import os
    from pathlib import Path

    import condperc

    env = {**os.environ, "PYTHONPATH": str(Path(condperc.__file__).parents[1])}
    first = subprocess.Popen([sys.executable, "-m", "condperc", *args, "--runs", "6",
                              "--out", str(folder)], stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE, text=True, env=env)
    lock = folder / ".lock"
    deadline = time.monotonic() + 120
    while not (lock.exists() and lock.read_text().strip()) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert lock.read_text().strip() == str(first.pid)
    assert main([*args, "--runs", "3", "--out", str(folder)]) == 2
    assert f"(pid {first.pid})" in _one_line(capsys)
    assert first.wait(timeout=600) == 0
    with first.stderr:
        assert first.stderr.read() == ""
    assert json.loads((folder / "manifest.json").read_text())["runs"] == 6
    assert set(pd.read_csv(folder / "summary.csv")["runs"]) == {6}
