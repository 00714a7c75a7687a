"""Faults end in one line and exit status 2, with nothing half-written.

Covered here: a closed stdout pipe, an empty --out, netlist -o to paths
that cannot be written (missing folder, a file as folder, a folder as the
file, a name too long, a read-only folder), a malformed --scheduler
address, a full disk, Ctrl-C in an ensemble (exit 130, the finished runs
kept) and inside a compiled kernel, and mathtext in user labels.  The read-only folder and the full disk are a
small tmpfs mounted for the test when running as root (as CI does);
elsewhere the read-only folder is a chmod and the full disk is skipped.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import condperc
from condperc.cli.main import main

ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
#: The tests of ``saved_run`` run on one xdist worker (pytest --dist loadgroup), so
#: the module-scoped run is computed once.
SAVED_RUN = pytest.mark.xdist_group("faults-saved-run")


def _one_line(capsys):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def _status(argv):
    try:
        return main(argv)
    except SystemExit as exc:  # argparse refusals
        return exc.code


@contextlib.contextmanager
def _tmpfs(path: Path, options: str):
    """A tmpfs at ``path`` for the duration (root only); skip where it cannot be mounted."""
    if not ROOT or shutil.which("mount") is None:
        pytest.skip("mounting a small tmpfs needs root")
    path.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)],
                          capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({proc.stderr.strip()})")
    try:
        yield path
    finally:
        subprocess.run(["umount", str(path)], check=False)


def test_closed_stdout_pipe_is_not_a_traceback():
    # `condperc audit | head -1`: the reader is gone before condperc writes
    env = {**os.environ, "PYTHONPATH": str(Path(condperc.__file__).parents[1])}
    proc = subprocess.Popen([sys.executable, "-m", "condperc", "audit"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=120) == 141  # the shell's status for SIGPIPE
    assert err == ""


@pytest.mark.parametrize("command", [
    ["run", "--set", "rows=4"], ["sweep", "--set", "rows=4,5"], ["paper"],
])
def test_empty_out_is_refused_before_any_work(tmp_path, monkeypatch, capsys, command):
    # an empty --out is refused at once, not after the whole ensemble has been computed
    monkeypatch.chdir(tmp_path)
    assert _status([*command, "--out", ""]) == 2
    assert "--out: expected a path, got ''" in _one_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_run_experiment_refuses_an_empty_out():
    with pytest.raises(condperc.CondpercError, match="out: an empty folder name"):
        condperc.run_experiment(condperc.preset("paper", rows=4, cols=4), runs=1, out="")


@pytest.fixture(scope="module")
def saved_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("run") / "run.npz"
    params = condperc.preset("paper", rows=4, cols=4, boundary="free", t_max=20)
    condperc.simulate_etch(params, rng=3).save(path)
    return path


def _huge_displacements(saved_run, bad):
    """A copy of ``saved_run`` whose displacements header declares 10^9 x 16 x 2
    float64 (238 GiB) over 64 bytes of data."""
    import io
    import zipfile

    import numpy as np

    with zipfile.ZipFile(saved_run) as zf:
        members = {name: zf.read(name) for name in zf.namelist()}
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": "<f8", "fortran_order": False, "shape": (10**9, 16, 2)})
    members["displacements.npy"] = buf.getvalue() + bytes(64)
    with zipfile.ZipFile(bad, "w") as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return bad


def _netlist(saved_run, target):
    return _status(["netlist", str(saved_run), "--t", "20", "-o", str(target)])


@SAVED_RUN
@pytest.mark.parametrize("where, reason", [
    ("missing/deck.cir", "No such file or directory"),
    ("a_file/deck.cir", "Not a directory"),
    ("a_folder", "it is a folder; give a file name"),
    ("d" * 300 + ".cir", "File name too long"),
])
def test_netlist_to_a_path_that_cannot_be_written(tmp_path, capsys, saved_run, where, reason):
    (tmp_path / "a_file").write_text("mine\n")
    (tmp_path / "a_folder").mkdir()
    before = sorted(p.name for p in tmp_path.rglob("*"))
    assert _netlist(saved_run, tmp_path / where) == 2
    err = _one_line(capsys)
    assert f"cannot write ({reason})" in err
    assert sorted(p.name for p in tmp_path.rglob("*")) == before  # no temporary file left
    assert (tmp_path / "a_file").read_text() == "mine\n"


@SAVED_RUN
def test_netlist_into_a_read_only_folder(tmp_path, capsys, saved_run):
    if ROOT:  # root writes through permissions: a read-only mount
        ctx, reason = _tmpfs(tmp_path / "ro", "ro,size=64k"), "Read-only file system"
    else:
        ctx, reason = contextlib.nullcontext(tmp_path / "ro"), "Permission denied"
        (tmp_path / "ro").mkdir()
        (tmp_path / "ro").chmod(0o555)
    with ctx as folder:
        assert _netlist(saved_run, folder / "deck.cir") == 2
        assert f"cannot write ({reason})" in _one_line(capsys)
        assert list(folder.iterdir()) == []


def test_bad_scheduler_address_is_one_line(tmp_path, capsys):
    out = tmp_path / "out"
    assert _status(["run", "--set", "rows=4", "--set", "cols=4", "--runs", "1", "--quiet",
                    "--out", str(out), "--scheduler", "nonsense"]) == 2
    err = _one_line(capsys)
    assert "--scheduler: cannot reach nonsense (missing port number" in err
    assert not out.exists()


def test_full_disk_is_one_line_and_leaves_no_partial_file(tmp_path, capsys):
    # a 64 KiB tmpfs fills up during the run (measured: at run 3's contacts file)
    with _tmpfs(tmp_path / "small", "size=64k") as disk:
        out = disk / "out"
        assert _status(["run", "--set", "rows=5", "--set", "cols=5", "--set", "boundary=free",
                        "--set", "t_max=20", "--runs", "6", "--quiet", "--out", str(out)]) == 2
        err = _one_line(capsys)
        assert "cannot write (No space left on device)" in err
        assert list(disk.rglob(".*.tmp*")) == []  # no temporary file survives


@SAVED_RUN
@pytest.mark.parametrize("extra, message", [
    (["--t", "50"], "--t: must lie in [0, t_max = 20] of the run, got 50.0"),
    (["--transient", "--bias", "nan"], "--bias: must be finite and non-zero, got nan"),
    (["--t", "5", "--bias", "0"], "--bias: must be finite and non-zero, got 0.0"),
])
def test_netlist_refuses_times_and_biases_the_run_cannot_have(tmp_path, capsys, saved_run,
                                                              extra, message):
    # a time beyond the run's t_max would export the network at t_max under the wrong label,
    # and a NaN bias a deck no simulator reads: both are refused
    deck = tmp_path / "deck.cir"
    assert _status(["netlist", str(saved_run), *extra, "-o", str(deck)]) == 2
    assert message in _one_line(capsys)
    assert not deck.exists()


def _lattice_laplacian(n=30):
    import numpy as np
    import scipy.sparse as sp

    a = sp.diags([np.full(n - 1, -1.0), np.full(n, 2.0), np.full(n - 1, -1.0)],
                 [-1, 0, 1]).tocsc()
    b = np.zeros(n)
    b[0] = 1.0  # a chain of n + 1 unit resistors at 1 V: phi_k = 1 - k / (n + 1)
    return a, b


def test_cholmod_refusing_a_large_problem_falls_back_to_amg(monkeypatch):
    import numpy as np

    cholmod = pytest.importorskip("sksparse.cholmod", reason="scikit-sparse not installed")
    pytest.importorskip("pyamg")
    from condperc.circuit import _linalg

    def too_large(*args, **kwargs):
        raise cholmod.CholmodTooLargeError("problem too large")

    monkeypatch.setattr(cholmod, "analyze", too_large)
    a, b = _lattice_laplacian()
    x, used = _linalg.spd_solve(a, b, method="cholmod")
    assert used == "amg-cg"
    np.testing.assert_allclose(x, 1 - np.arange(1, 31) / 31, rtol=1e-10)
    monkeypatch.setattr(_linalg, "_have", lambda module: module != "pyamg")
    with pytest.raises(condperc.ConvergenceError, match="CHOLMOD cannot factorise the 30-unknown"
                                                        r" system \(problem too large\)"):
        _linalg.spd_solve(a, b, method="cholmod")


KILLED_PARENT = """
import condperc as cp

if __name__ == "__main__":
    p = cp.preset("paper", rows=8, cols=8, boundary="free", t_max=26)
    cp.run_experiment(p, runs=40, rng=1, workers=2, progress=False)
"""


def _descendants(pid: int) -> tuple[list[int], list[int]]:
    """The processes below ``pid`` (children, theirs, ...) and those of them without children."""
    parent_of = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        fields = _stat(int(stat.parent.name))
        if fields is not None:
            parent_of[int(stat.parent.name)] = int(fields[1])
    below, level = [], [pid]
    while level:
        level = [p for p, pp in parent_of.items() if pp in level]
        below += level
    return below, [p for p in below if p not in parent_of.values()]


def _stat(pid: int) -> list[str] | None:
    """The fields of /proc/<pid>/stat after the command name (None if it is gone)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far (0 if it is gone)."""
    fields = _stat(pid)
    return 0.0 if fields is None else (int(fields[11]) + int(fields[12])) / os.sysconf(
        "SC_CLK_TCK")


def _running(pid: int) -> bool:
    fields = _stat(pid)
    return fields is not None and fields[0] != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
@pytest.mark.slow
def test_pool_workers_end_with_a_killed_parent(tmp_path):
    # a worker deep in an etch must end with its parent, even after kill -9, or it runs
    # on with no one to take its result (_scheduler._exit_with_parent)
    import signal
    import time

    script = tmp_path / "ensemble.py"
    script.write_text(KILLED_PARENT)
    env = {**os.environ, "PYTHONPATH": str(Path(condperc.__file__).parents[1])}
    parent = subprocess.Popen([sys.executable, str(script)], env=env, stderr=subprocess.DEVNULL)
    workers: list[int] = []
    try:
        # the pool's processes: its fork server, the workers forked from it and the
        # resource tracker; wait until two of them are inside their etches (past the
        # import of condperc, about 2 s of CPU, which the fork server alone pays)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            workers, leaves = _descendants(parent.pid)
            if sum(_cpu_seconds(w) > 0.5 for w in leaves) >= 2:
                break
            time.sleep(0.2)
        assert len(workers) >= 3 and all(_running(w) for w in workers)
    finally:
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=30)
    deadline = time.monotonic() + 5
    while any(_running(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    alive = [w for w in workers if _running(w)]
    for w in alive:  # do not leave them behind if the test fails
        os.kill(w, signal.SIGKILL)
    assert alive == []


@pytest.mark.ngspice
def test_ctrl_c_during_a_long_shared_ngspice_run_is_honoured_at_once():
    # Ctrl-C must stop a shared-library ngspice run at once rather than wait for it to
    # return; this deck takes about 3.5 s (1e6 forced time steps)
    import signal
    import threading
    import time

    from condperc.circuit import _spice

    deck = "long\nV1 a 0 DC 1\nR1 a b 1k\nR2 b 0 1k\n.tran 1e-9 1e-3 0 1e-9\n.end\n"
    _spice.run_deck("warm\nV1 a 0 DC 1\nR1 a 0 1k\n.op\n.end\n")  # load the library first
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        _spice.run_deck(deck)
    assert time.monotonic() - start < 1.5
    # the helper thread finishes ngspice's run, cleans the library and frees it
    assert _spice._LOCK.acquire(timeout=60)
    _spice._LOCK.release()
    vec = _spice.run_deck("after\nV1 a 0 DC 2\nR1 a 0 1k\n.op\n.end\n")
    assert vec["i(v1)"][-1] == pytest.approx(-2e-3, rel=1e-12)  # 2 V across 1 kOhm


def test_solve_reads_only_regular_files_of_bounded_size(tmp_path, capsys, monkeypatch):
    from condperc.circuit import _netlist

    for path in ("/dev/zero", str(tmp_path)):  # /dev/zero was read without end
        assert _status(["solve", path]) == 2
        assert "not a regular file (a deck is a text file)" in _one_line(capsys)
    deck = tmp_path / "deck.cir"
    deck.write_text("c\nV1 a 0 DC 1\nR1 a 0 1k\n")  # 24 bytes
    monkeypatch.setattr(_netlist, "MAX_DECK_BYTES", 20)
    assert _status(["solve", str(deck)]) == 2
    assert "deck.cir: 24 bytes; the limit is 20" in _one_line(capsys)


@pytest.mark.xdist_group("paper-study")  # tests/test_study.py
def test_paper_removes_stale_temporaries_and_respects_a_lock(tmp_path, capsys, paper_study):
    # temporaries left by a process killed while drawing are removed under the lock;
    # the report folder is a copy of the session's study (tests/conftest.py), whose
    # main ensembles are resumed (the sliding model's, without the finite-size part:
    # --sizes ""), so the study redraws their figures without etching again
    import fcntl

    from _shared import PAPER_STUDY_ARGS

    out = tmp_path / "report"
    shutil.copytree(paper_study, out)
    (out / "figures" / "sliding" / "fig6_paper.png").unlink()
    stale = out / "figures" / "sliding" / ".fig6_paper.png.4242.0badcafe.tmp.png"
    stale.write_bytes(b"half a png")
    top = out / "figures" / ".models.png.4242.0badcafe.tmp.png"
    top.write_bytes(b"half a png")
    runs_and_size = PAPER_STUDY_ARGS[:4]
    assert runs_and_size[0::2] == ("--runs", "--size")
    small = ["paper", *runs_and_size, "--sizes", "", "--contact-model", "sliding",
             "--out", str(out), "--quiet"]
    fd = os.open(out / ".lock", os.O_RDWR | os.O_CREAT, 0o666)
    try:  # another process (here: another open file) is writing the report
        fcntl.flock(fd, fcntl.LOCK_EX)
        os.write(fd, b"4242\n")
        assert _status(small) == 2
        assert "in use by another condperc process (pid 4242)" in _one_line(capsys)
        assert stale.exists() and top.exists()
    finally:
        os.close(fd)
    assert _status(small) == 0
    assert not stale.exists() and not top.exists()
    assert (out / "figures" / "sliding" / "fig6_paper.png").exists()


@pytest.mark.slow
def test_script_without_main_guard_is_told_why_the_pool_broke(tmp_path):
    # a pool broken by a script without a main guard is explained in one line
    script = tmp_path / "noguard.py"
    script.write_text("import condperc as cp\n"
                      "p = cp.preset('paper', rows=4, cols=4, t_max=2)\n"
                      "cp.run_experiment(p, runs=4, rng=1, workers=2, progress=False)\n")
    env = {**os.environ, "PYTHONPATH": str(Path(condperc.__file__).parents[1])}
    proc = subprocess.run([sys.executable, str(script)], env=env, capture_output=True,
                          text=True, timeout=300, check=False)
    assert proc.returncode == 1
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("condperc._errors.CondpercError: workers: a worker process ended")
    assert "if __name__ == \"__main__\":" in last


def test_terminal_escapes_in_a_deck_are_not_printed_raw(tmp_path, capsys):
    deck = tmp_path / "esc.cir"
    deck.write_text("c\nV1 a 0 DC 1\nR1 a 0 1k\nQ\x1b[2Jbad a 0 1\n")
    assert _status(["solve", str(deck)]) == 2
    err = _one_line(capsys)
    assert "\x1b" not in err and "element Q\\x1b[2Jbad is refused" in err


def test_a_write_error_is_one_line_and_still_an_oserror(tmp_path):
    # callers that catch OSError around a write (figures, lab files) keep working, and
    # their own "cannot write (reason)" gets the reason, not a second prefix
    from condperc._errors import OutputFileError
    from condperc._io import atomic_write_text

    target = tmp_path / "missing" / "x.txt"
    with pytest.raises(OSError) as info:
        atomic_write_text(target, "x")
    exc = info.value
    assert isinstance(exc, OutputFileError) and isinstance(exc, condperc.CondpercError)
    assert str(exc) == f"{target}: cannot write (No such file or directory)"
    assert exc.strerror == "No such file or directory" and exc.errno == 2
    assert exc.filename == str(target)


def test_mathtext_in_user_labels_is_drawn_as_text(tmp_path):
    # user text (a material label, a lab file name) is drawn literally: "$x_^$" must not
    # be parsed as mathtext, which would fail after the data were written
    from pathlib import Path

    import numpy as np

    from condperc import labdata, plotting

    label = "Au $x_^$ sample"
    run = condperc.simulate_etch(condperc.Params(rows=4, cols=4, t_max=6.0, material=label),
                                 rng=1)
    axes = plotting.plot_snapshots(run)
    fig = axes[0].figure
    plotting.save_figure(fig, tmp_path / "snapshots.png", caption="snapshots")
    assert "Au \\$x_^\\$ sample" in fig.get_suptitle()  # escaped: drawn as typed
    model = labdata.demo_model()
    c = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
                                current_scale=2.5, times_s=np.linspace(0, 1800, 240),
                                noise_A=1e-5, rng=1)
    lab = labdata.LabCurve(c.time_s, c.current_A, source=Path("lab $x_^$.csv"))
    written = labdata.save_figures(labdata.fit(lab, model), tmp_path / "lab")
    assert {"overlay.png", "residuals.png"} <= set(written)


def test_ctrl_c_keeps_the_finished_runs_and_says_so(tmp_path, caplog):
    # SIGINT once one run is checkpointed: exit 130, one line naming the runs kept,
    # no partial file; the same command then resumes from them (none is redone)
    import re
    import signal
    import time

    out = tmp_path / "out"
    argv = ["run", "--set", "rows=5", "--set", "cols=5", "--set", "t_max=10", "--runs", "3",
            "--out", str(out), "--quiet", "--no-figures"]
    proc = subprocess.Popen([sys.executable, "-m", "condperc", *argv], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if (out / "runs").is_dir() and list((out / "runs").glob("run-*.npz")):
            proc.send_signal(signal.SIGINT)
            break
        time.sleep(0.02)
    err = proc.communicate(timeout=60)[1].strip()
    assert proc.returncode == 130, "the ensemble finished before it could be interrupted"
    assert len(err.splitlines()) == 1, err
    kept = sorted(p.name for p in (out / "runs").glob("run-[0-9][0-9][0-9][0-9][0-9].npz"))
    m = re.fullmatch(r"condperc run: interrupted; (\d) of 3 runs are saved in (.*); the same "
                     r"command resumes from them", err)
    assert m and int(m.group(1)) == len(kept) and m.group(2) == str(out), err
    assert not list(out.rglob(".*.tmp*")) and not (out / "summary.csv").exists()
    saved = {name: (out / "runs" / name).read_bytes() for name in kept}
    with caplog.at_level("WARNING", logger="condperc"):
        assert main(argv) == 0
    assert not [r for r in caplog.records if "damaged" in r.getMessage()]
    assert {name: (out / "runs" / name).read_bytes() for name in kept} == saved  # reused


def test_ctrl_c_inside_a_compiled_kernel_is_one_line(monkeypatch, capsys):
    # numba turns a KeyboardInterrupt met in a kernel into a SystemError whose context
    # is the interrupt; any other SystemError is a bug and is raised as it is
    import condperc.cli.audit

    def interrupted_kernel(args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("<numba kernel> returned a result with an exception set") from exc

    monkeypatch.setattr(condperc.cli.audit, "run", interrupted_kernel)
    assert main(["audit"]) == 130
    assert _one_line(capsys) == "condperc audit: interrupted"

    def broken(args):
        raise SystemError("a bug")

    monkeypatch.setattr(condperc.cli.audit, "run", broken)
    with pytest.raises(SystemError, match="a bug"):
        main(["audit"])


@SAVED_RUN
def test_a_run_file_declaring_a_huge_array_is_one_line(tmp_path, capsys, saved_run):
    # displacements' header declares 10^9 x 16 x 2 float64 (238 GiB) over 64 bytes:
    # refused in one line (out of memory, or naming the file where the allocation passes
    # or load_run checks the headers first)
    bad = _huge_displacements(saved_run, tmp_path / "bad.npz")
    target = tmp_path / "deck.cir"
    assert _status(["netlist", str(bad), "--t", "20", "-o", str(target)]) == 2
    err = _one_line(capsys)
    assert ("condperc netlist: error: out of memory (Unable to allocate 238. GiB" in err
            or err.startswith(f"condperc netlist: error: {bad}: "))
    assert not target.exists()


def test_compare_reads_only_regular_lab_files_of_bounded_size(tmp_path, capsys, monkeypatch):
    from condperc.labdata import _read

    lab = tmp_path / "lab.csv"
    lab.write_text("time (s),current (A)\n0,1\n")  # 25 bytes
    monkeypatch.setattr(_read, "MAX_LAB_BYTES", 20)
    assert _status(["compare", str(lab), "--run", str(tmp_path / "model")]) == 2
    assert "lab.csv: 25 bytes; the limit is 20" in _one_line(capsys)
    assert _status(["compare", "/dev/zero", "--run", str(tmp_path / "model")]) == 2
    assert "/dev/zero: not a regular file" in _one_line(capsys)
    assert not (tmp_path / "model").exists()


@SAVED_RUN
def test_load_run_checks_shapes_before_reading(tmp_path, saved_run):
    import numpy as np

    bad = _huge_displacements(saved_run, tmp_path / "bad.npz")
    with pytest.raises(condperc.InputFileError,
                       match="displacements declares 256000000000 bytes of data but holds 64"):
        condperc.load_run(bad)
    with np.load(saved_run) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["displacements"] = arrays["displacements"][:, :5]
    np.savez(tmp_path / "short.npz", **arrays)
    with pytest.raises(condperc.InputFileError, match=r"displacements: expected shape"):
        condperc.load_run(tmp_path / "short.npz")
