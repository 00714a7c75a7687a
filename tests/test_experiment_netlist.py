"""Decks exported from an experiment folder re-solve to the conductance stored in runs.nc."""

import json

import numpy as np
import pytest
import xarray as xr

import condperc as cp
from condperc.cli.main import main

# one xdist worker runs this module (pytest --dist loadgroup), so its
# module-scoped folder is computed once
pytestmark = pytest.mark.xdist_group("experiment-netlist")

# Log-normal junctions, so the export must redraw each run's resistances exactly.
PARAMS = cp.preset("paper", rows=8, cols=5, boundary="free", t_max=16.0,
                   contact_resistance_model="lognormal", contact_resistance_sigma=0.8)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("exp") / "out"
    cp.run_experiment(PARAMS, runs=2, rng=3, out=out, progress=False, figures=False)
    return out


@pytest.mark.parametrize("backend", ["kirchhoff", pytest.param("ngspice",
                                                                marks=pytest.mark.ngspice)])
def test_exported_op_deck_resolves_to_the_stored_conductance(folder, tmp_path, capsys, backend):
    with xr.open_dataset(folder / "runs.nc") as ds:
        g = ds["conductance_S"].values
        times = ds["t"].values
    k, it = np.argwhere(g > 0)[-1]  # a conducting snapshot
    deck = tmp_path / "run.cir"
    assert main(["netlist", str(folder), "--run", str(k), "--t", str(times[it]),
                 "-o", str(deck)]) == 0
    capsys.readouterr()
    assert main(["solve", str(deck), "--backend", backend, "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["conductance_S"] == pytest.approx(g[k, it], rel=1e-9)
    assert got["current_A"] == pytest.approx(PARAMS.bias_voltage * g[k, it], rel=1e-9)


@pytest.mark.ngspice
def test_exported_transient_deck_gives_the_stored_current(folder, tmp_path):
    from condperc._record import open_result_run
    from condperc.circuit import ngspice_transient

    run, params, rng = open_result_run(folder, 1)
    with xr.open_dataset(folder / "runs.nc") as ds:
        stored = ds["current_A"].values[1]
        times = ds["t"].values
    tr = ngspice_transient(run, params=params, times=times, rng=rng)
    snap, current = tr.times, tr.current
    np.testing.assert_allclose(snap, times)
    # the transient I(t) equals bias * G(t) of the Kirchhoff backend to 1e-6
    np.testing.assert_allclose(current, stored, rtol=1e-6,
                               atol=1e-6 * np.abs(stored).max())


@pytest.mark.parametrize("argv, message", [
    (["--t", "3", "-o", "x.cir"], "--run: give the run index K"),
    (["--run", "7", "--t", "3", "-o", "x.cir"], "has no run 7"),
])
def test_bad_folder_requests(folder, tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    assert main(["netlist", str(folder), *argv]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x.cir").exists()


def test_not_a_result_folder(tmp_path, capsys):
    assert main(["netlist", str(tmp_path), "--run", "0", "--t", "3", "-o",
                 str(tmp_path / "x.cir")]) == 2
    assert "not a condperc result folder" in capsys.readouterr().err
