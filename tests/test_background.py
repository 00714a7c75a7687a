"""Leakage in parallel with the array: Params.background_conductance and the lab fit."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from _lab import model_folder

import condperc as cp
from condperc import labdata
from condperc.circuit import build_network, conductance_history, solve
from condperc.circuit._bonds import lattice_bonds, uniform_bond_history
from condperc.cli.main import main


def test_background_in_parallel_with_a_full_lattice():
    # G = rows / ((cols - 1) R_c + 2 R_e) + G_bg (Kirchhoff: parallel conductances add)
    rows, cols, g_bg = 3, 5, 2.5e-4
    p = cp.preset("paper", rows=rows, cols=cols, wire_resistance=False,
                  background_conductance=g_bg)
    b = lattice_bonds(rows, cols)
    hist = cp.ContactHistory(rows, cols, cp.Contacts(b[:, 0], b[:, 1], np.zeros(len(b))))
    expected = rows / ((cols - 1) * 100.0 + 2 * 10.0) + g_bg
    assert solve(build_network(hist, 1.0, p)).conductance == pytest.approx(expected, rel=1e-13)
    assert conductance_history(hist, times=[1.0], params=p).conductance[0] == pytest.approx(expected, rel=1e-13)


def test_background_is_the_whole_conductance_before_the_array_conducts():
    hist = uniform_bond_history(6, 6, rng=2, t_scale=13.0)
    times = np.arange(0.0, 14.0)
    p = cp.preset("paper", rows=6, cols=6)
    g = conductance_history(hist, times=times, params=p).conductance
    gb = conductance_history(hist, times=times,
                             params=p.replace(background_conductance="3 uS")).conductance
    assert g[0] == 0.0 and gb[0] == 3e-6
    np.testing.assert_allclose(gb - 3e-6, g, rtol=0, atol=1e-15)
    # the network built at one time carries the same leakage (one extra resistor)
    net = build_network(hist, 13.0, p.replace(background_conductance="3 uS"))
    assert solve(net).conductance == pytest.approx(gb[-1], rel=1e-12)


@pytest.mark.ngspice
def test_background_in_the_netlist_and_in_ngspice():
    hist = uniform_bond_history(5, 5, rng=4, t_scale=13.0)
    p = cp.preset("paper", rows=5, cols=5, background_conductance=1e-4)
    net = build_network(hist, 6.0, p)
    ref = solve(net).conductance
    assert solve(net, backend="ngspice").conductance == pytest.approx(ref, rel=1e-9)


def _with_background(curve, background_A):
    return dataclasses.replace(curve, current_A=curve.current_A + background_A)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_fit_background_recovers_the_leakage(seed):
    # synthetic truth: tau = 120 s, t0 = 60 s, a = 2.5, I_bg = 0.3 mA (a third of the
    # model's full current), 5e-5 A white noise; every estimate within 3 sigma
    model = labdata.demo_model()
    truth = np.array([120.0, 60.0, 2.5, 3e-4])
    curve = labdata.synthetic_curve(model, time_scale_s=truth[0], time_offset_s=truth[1],
                                    current_scale=truth[2], noise_A=5e-5, rng=seed,
                                    times_s=np.linspace(0, 1800, 240))
    result = labdata.fit_background(_with_background(curve, truth[3]), model, bias_voltage=0.1)
    f = result.fit
    est = np.array([f.time_scale_s, f.time_offset_s, f.current_scale, result.background_A])
    err = np.array([f.time_scale_s_err, f.time_offset_s_err, f.current_scale_err,
                    result.background_A_err])
    assert np.all(np.abs(est - truth) < 3 * err), (est, err)
    assert result.background_S == pytest.approx(result.background_A / 0.1, rel=1e-12)
    assert result.ok and f.r_squared > 0.99
    if seed == 1:
        # without the background term the same curve biases tau by more than 10 sigma
        plain = labdata.fit(_with_background(curve, truth[3]), model)
        assert abs(plain.time_scale_s - truth[0]) > 10 * f.time_scale_s_err


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return model_folder(tmp_path_factory.mktemp("run"))


def test_compare_fit_background_cli(run_dir, tmp_path, capsys):
    model = labdata.ModelCurve.from_folder(run_dir)
    curve = labdata.synthetic_curve(model, time_scale_s=90.0, time_offset_s=120.0,
                                    current_scale=0.4, times_s=np.linspace(0, 1500, 200),
                                    noise_A=4e-6, rng=3)
    lab = labdata.write_curve(_with_background(curve, 1e-4), tmp_path / "lab.csv",
                              time_unit="s", current_unit="uA")
    out = tmp_path / "cmp"
    assert main(["compare", str(lab), "--run", str(run_dir), "--fit-background", "--json",
                 "--bias", "0.1", "--out", str(out), "--no-figures"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert abs(data["background_A"] - 1e-4) < 3 * data["background_A_err"]
    assert data["background_S"] == pytest.approx(data["background_A"] / 0.1, rel=1e-12)
    assert abs(data["time_scale_s"] - 90.0) < 3 * data["time_scale_s_err"]
    assert json.loads((out / "compare.json").read_text()) == data
    assert main(["compare", str(lab), "--run", str(run_dir), "--fit-background",
                 "--bias", "0.1", "--out", str(out), "--no-figures"]) == 0
    assert "background I_bg = " in capsys.readouterr().out


def test_background_conductance_must_not_be_negative(capsys):
    with pytest.raises(cp.ParameterError, match="background_conductance"):
        cp.preset("paper", background_conductance=-1e-6)
    assert main(["params", "--set", "background_conductance=-1uS"]) == 2
    assert capsys.readouterr().err.count("\n") == 1
