"""Verified checkpoints: a damaged or foreign one is reported and recomputed.

The reference is the same experiment run cleanly: after any damage, the
resumed folder must hold byte-identical summary.csv and the same runs.nc
values (runs are seeded per index, so a recomputed run is the same run).
"""

from __future__ import annotations

import logging
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import condperc
from condperc._checkpoints import checkpoint_arrays
from condperc.cli.main import main

# one xdist worker runs this module (pytest --dist loadgroup), so its
# module-scoped results are computed once
pytestmark = pytest.mark.xdist_group("checkpoints")

# 5 x 5 free arrays to t = 20 in etch steps of 0.1 (half the steps of the default
# 0.05, and each damaged checkpoint costs its run's etch again), welded contacts
# (the checkpoints and contact files hold the same arrays in both contact models,
# and a welded etch takes a fifth of the time): every run conducts by the end
# (measured: G(20) 8.4 to 10.4 mS, mean 9.9 mS)
ARGS = ["--set", "rows=5", "--set", "cols=5", "--set", "boundary=free", "--set", "t_max=20",
        "--set", "dt=0.1", "--set", "contact_model=welded", "--quiet", "--no-figures",
        "--runs", "6", "--rng", "11"]


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    out = tmp_path_factory.mktemp("clean") / "out"
    assert main(["run", *ARGS, "--out", str(out)]) == 0
    return out


def _values(folder):
    with xr.open_dataset(folder / "runs.nc") as ds:
        return {name: ds[name].values.copy() for name in ds.data_vars}


def _truncate(p, folder):
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def _flip(p, folder):
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0xFF
    p.write_bytes(bytes(data))


def _empty(p, folder):
    p.write_bytes(b"")


def _swap(p, folder):  # the issue: run-00004's stats copied over run-00003's
    shutil.copyfile(folder / "runs" / "run-00004.npz", p)


def _wrong_shape(p, folder):
    # a well-formed checkpoint of run 3 with the right index, seed, hashes and a
    # valid checksum, but conductance over 2 times instead of 20
    with np.load(p, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files if not k.startswith("_")}
        seed, sha = str(data["_seed"]), str(data["_contacts_sha256"])
    arrays["conductance_S"] = arrays["conductance_S"][:2]
    with open(p, "wb") as fh:
        np.savez(fh, **checkpoint_arrays(arrays, 3, seed, sha))


def _header_of(shape, dtype="<f8") -> bytes:
    import io

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": dtype, "fortran_order": False, "shape": shape})
    return buf.getvalue()


def _huge_header(p, folder):
    # conductance_S's header declares 10^9 values (7.45 GiB) over the 20 it holds
    with zipfile.ZipFile(p) as zf:
        members = {name: zf.read(name) for name in zf.namelist()}
    old = members["conductance_S.npy"]
    members["conductance_S.npy"] = _header_of((10**9,)) + old[-20 * 8:]
    with zipfile.ZipFile(p, "w") as zf:
        for name, data in members.items():
            zf.writestr(name, data)


def _foreign_zip(p, folder):
    with zipfile.ZipFile(p, "w") as zf:
        zf.writestr("readme.txt", "not a checkpoint")


DAMAGE = {"truncate": (_truncate, "unreadable"), "flip": (_flip, ""),
          "empty": (_empty, "an empty file"),
          "swap": (_swap, "it belongs to run 4, not run 3"),
          "wrong_shape": (_wrong_shape, "conductance_S has shape (2,), expected (20,)"),
          "huge_header": (_huge_header, "conductance_S declares 8000000000 bytes; at most"),
          "foreign_zip": (_foreign_zip, "not a condperc checkpoint")}


CASES = [(how, "runs") for how in DAMAGE] + [
    (how, "contacts") for how in DAMAGE
    if how not in ("wrong_shape", "huge_header")]  # contacts: the etch's format


@pytest.mark.parametrize("how, where", CASES)
def test_damaged_checkpoint_is_reported_and_recomputed(clean, tmp_path, caplog, how, where):
    folder = tmp_path / "out"
    shutil.copytree(clean, folder)
    damage, reason = DAMAGE[how]
    if where == "contacts" and how == "swap":
        shutil.copyfile(folder / "contacts" / "run-00004.npz",
                        folder / "contacts" / "run-00003.npz")
        reason = "contacts/run-00003.npz does not match it"
    elif where == "contacts":
        damage(folder / "contacts" / "run-00003.npz", folder)
        reason = "contacts/run-00003.npz does not match it"
    else:
        damage(folder / "runs" / "run-00003.npz", folder)
    with caplog.at_level(logging.WARNING, logger="condperc"):
        assert main(["run", *ARGS, "--out", str(folder)]) == 0
    (record,) = caplog.records
    message = record.getMessage()
    assert "run-00003.npz: damaged checkpoint" in message and reason in message
    assert "run 3 is computed again" in message and "\n" not in message
    assert (folder / "summary.csv").read_bytes() == (clean / "summary.csv").read_bytes()
    got, want = _values(folder), _values(clean)
    assert got.keys() == want.keys() and want["conductance_S"][:, -1].min() > 0
    for name in want:
        np.testing.assert_array_equal(got[name], want[name])
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="condperc"):  # repaired: nothing to report
        assert main(["run", *ARGS, "--out", str(folder)]) == 0
    assert not caplog.records


def test_damaged_etch_state_is_reported_and_the_etch_restarts(clean, tmp_path, caplog):
    folder = tmp_path / "out"
    shutil.copytree(clean, folder)
    (folder / "runs" / "run-00003.npz").unlink()
    (folder / "runs" / "run-00003.etch.npz").write_bytes(b"PK\x03\x04 truncated")
    with caplog.at_level(logging.WARNING, logger="condperc"):
        assert main(["run", *ARGS, "--out", str(folder)]) == 0
    (record,) = caplog.records
    assert "run-00003.etch.npz: damaged etch checkpoint (unreadable" in record.getMessage()
    assert not (folder / "runs" / "run-00003.etch.npz").exists()
    assert (folder / "summary.csv").read_bytes() == (clean / "summary.csv").read_bytes()


def test_an_array_declaring_more_than_it_holds_is_refused_before_reading(tmp_path):
    # the header says 10^9 float64 (8e9 bytes), the member holds 64 bytes
    from condperc._checkpoints import etch_checkpoint_problem
    from condperc._io import npz_headers

    p = tmp_path / "run-00000.etch.npz"
    with zipfile.ZipFile(p, "w") as zf:
        zf.writestr("format.npy", _header_of((), "<U24") + "condperc.etch-checkpoint".encode(
            "utf-32-le"))
        zf.writestr("u.npy", _header_of((10**9,)) + bytes(64))
    assert etch_checkpoint_problem(p, {}) == (
        "unreadable (u declares 8000000000 bytes of data but holds 64 (damaged))")
    np.savez(tmp_path / "ok.npz", a=np.zeros((3, 2)), b=np.array("x"))
    assert npz_headers(tmp_path / "ok.npz") == {"a": ((3, 2), np.dtype("<f8")),
                                                "b": ((), np.dtype("<U1"))}
    with pytest.raises(condperc.InputFileError, match="a declares 48 bytes; at most 40"):
        npz_headers(tmp_path / "ok.npz", max_bytes=40)
    np.savez(tmp_path / "obj.npz", a=np.array([None, 1], dtype=object))
    with pytest.raises(condperc.InputFileError, match="a holds Python objects"):
        npz_headers(tmp_path / "obj.npz")


def test_netlist_of_a_damaged_run_is_one_line(clean, tmp_path, capsys):
    # a truncated contacts file is never taken for a finished run: netlist says so in one line
    folder = tmp_path / "out"
    shutil.copytree(clean, folder)
    _truncate(folder / "contacts" / "run-00003.npz", folder)
    deck = tmp_path / "run3.cir"
    assert main(["netlist", str(folder), "--run", "3", "--t", "3", "-o", str(deck)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "run-00003.npz: not verified" in err
    assert not deck.exists()


def test_report_is_one_line_on_stderr(clean, tmp_path):
    folder = tmp_path / "out"
    shutil.copytree(clean, folder)
    _flip(folder / "runs" / "run-00002.npz", folder)
    env = {**os.environ, "PYTHONPATH": str(Path(condperc.__file__).parents[1])}
    proc = subprocess.run([sys.executable, "-m", "condperc", "run", *ARGS, "--out", str(folder)],
                          capture_output=True, text=True, check=False, env=env)
    assert proc.returncode == 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(str(folder / "runs" / "run-00002.npz"))
