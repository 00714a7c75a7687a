"""Hypothesis on the lab CSV reader, and output folders that cannot be written."""

import warnings

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import condperc as cp
from condperc.cli.main import main
from condperc.labdata import LabDataWarning, read_curve

header = st.sampled_from(["time (s),current (A)", "t [min]\tI [uA]", "Time Current Voltage",
                          "time (s),current (furlong)", "time (V),current (A)", "x,y", "",
                          "# comment\ntime (ms);current (nA)", "time (s),current (A),"])
cell = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                 st.integers(-10**6, 10**6).map(str),
                 st.sampled_from(["", "nan", "1e400", "abc", "1,5", "--", "0x1"]))
row = st.lists(cell, min_size=0, max_size=4).map(lambda cs: ",".join(cs))


@settings(max_examples=300, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(head=header, rows=st.lists(row, max_size=12), tail=st.text(max_size=30))
def test_lab_reader_raises_only_condperc_errors(tmp_path, head, rows, tail):
    path = tmp_path / "lab.csv"
    path.write_text("\n".join([head, *rows]) + "\n" + tail, encoding="utf-8",
                    errors="surrogatepass")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabDataWarning)  # repairs are allowed, and counted
        try:
            curve = read_curve(path)
        except cp.CondpercError as exc:
            assert "\n" not in str(exc)
        else:
            assert len(curve.time_s) >= 5


def test_output_folder_below_a_file_is_refused(tmp_path, capsys):
    # An output folder that cannot be created (its parent is a file): one line,
    # exit 2, nothing written.  (Permission bits do not stop root, who runs CI.)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["run", "--runs", "1", "--quiet", "--out", str(blocker / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "cannot write the output folder" in err and len(err.splitlines()) == 1
    assert blocker.read_text() == "x"


@pytest.mark.parametrize("cmd", [["sweep", "--set", "rows=5,6"], ["paper", "--runs", "2"]])
def test_other_commands_refuse_it_too(tmp_path, capsys, cmd):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main([*cmd, "--quiet", "--out", str(blocker / "out")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def _lock(monkeypatch, folder):
    """Make ``folder`` unreadable the way a permission or a broken mount does.

    Root (who runs CI) ignores permission bits, so listing, reading and
    creating folders under ``folder`` raise PermissionError by substitution.
    """
    import pathlib

    folder = pathlib.Path(folder)
    iterdir, read_text, mkdir = pathlib.Path.iterdir, pathlib.Path.read_text, pathlib.Path.mkdir

    def locked(path):
        return path == folder or folder in path.parents

    def no_iterdir(self):
        if locked(self):
            raise PermissionError(13, "Permission denied", str(self))
        return iterdir(self)

    def no_read(self, *args, **kwargs):
        if locked(self):
            raise PermissionError(13, "Permission denied", str(self))
        return read_text(self, *args, **kwargs)

    def no_mkdir(self, *args, **kwargs):
        if folder in self.parents:
            raise PermissionError(13, "Permission denied", str(self))
        return mkdir(self, *args, **kwargs)

    monkeypatch.setattr(pathlib.Path, "iterdir", no_iterdir)
    monkeypatch.setattr(pathlib.Path, "mkdir", no_mkdir)
    monkeypatch.setattr(pathlib.Path, "read_text", no_read)


@pytest.mark.parametrize("cmd", [["run", "--runs", "1"], ["sweep", "--set", "rows=5,6"],
                                 ["paper", "--runs", "2"]])
@pytest.mark.parametrize("with_manifest", [False, True])
def test_unreadable_output_folder_is_refused(tmp_path, capsys, monkeypatch, cmd, with_manifest):
    out = tmp_path / "out"
    out.mkdir()
    if with_manifest:  # an earlier experiment's folder whose manifest cannot be read
        (out / "manifest.json").write_text("{}")
    _lock(monkeypatch, out)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    assert main([*cmd, "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert str(out) in err and ("cannot read the output folder" in err
                                or "unreadable manifest" in err
                                or "cannot write the output folder" in err)
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.rglob("*")) == before  # nothing written
