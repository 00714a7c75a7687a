"""Short reprs and table exports of the result classes."""

import numpy as np
import pytest

import condperc as cp
from condperc.circuit import build_network, solve
from condperc.percolation import history_stats, random_bond_history


@pytest.fixture(scope="module")
def bonds():
    # random bond percolation on 12 x 12, bonds present with probability t
    return random_bond_history(12, 12, rng=5, times=[0.2, 0.4, 0.6])


def test_contact_history_repr_is_one_line(bonds):
    assert repr(bonds) == (f"ContactHistory(12x12, {len(bonds.contacts)} contacts, "
                           "t = 0.2..0.6, rigid)")


def test_etch_run_repr_names_convergence():
    run = cp.simulate_etch(cp.preset("paper", rows=4, cols=4, t_max=5.0), rng=1)
    # the base class's repr: EtchRun's own dataclass repr replaces it until EtchRun
    # is declared with repr=False (condperc/mechanics/_run.py)
    text = cp.ContactHistory.__repr__(run)
    assert text == f"EtchRun(4x4, {len(run.contacts)} contacts, t = 1..5, rigid, converged)"


def test_history_stats_repr_and_tables(bonds):
    stats = history_stats(bonds)
    n = int(np.count_nonzero(stats.spans))
    assert repr(stats) == (f"HistoryStats(12x12, 3 times t = 0.2..0.6, spans at {n} of 3 "
                           f"times, largest cluster {stats.largest[-1]} at t = 0.6)")
    df = stats.to_dataframe()
    assert list(df["t"]) == [0.2, 0.4, 0.6]
    np.testing.assert_array_equal(df["largest"], stats.largest)
    ds = stats.to_xarray()
    np.testing.assert_array_equal(ds["p_contact"].values, stats.p_contact)
    assert ds.attrs["rows"] == 12


def test_circuit_solution_repr_and_per_resistor_table(bonds):
    net = build_network(bonds, 0.6)
    sol = solve(net, bias_voltage=0.1)
    text = repr(sol)
    assert text.startswith("CircuitSolution(G = ") and "at 100 mV" in text and "\n" not in text
    df = sol.to_dataframe(net)
    assert len(df) == net.n_resistors
    # each resistor's current is its conductance times the potential drop across it
    phi = np.nan_to_num(sol.potentials)
    np.testing.assert_allclose(df["current_A"],
                               df["conductance_S"] * (phi[df["node_a"]] - phi[df["node_b"]]),
                               atol=1e-12 * sol.current)
    assert sol.to_xarray(net).attrs["conductance_S"] == sol.conductance
    with pytest.raises(cp.CondpercError, match="resistors"):
        sol.to_dataframe(build_network(bonds, 0.2))


def test_experiment_result_repr_and_tables(tmp_path):
    params = cp.preset("paper", rows=4, cols=4, t_max=4.0)
    res = cp.run_experiment(params, runs=2, rng=1, progress=False)
    assert repr(res) == ("ExperimentResult(2 runs of 4x4 rigid, t = 1..4, rng 1, "
                         "P_span(4) = 0.00, mean G = 0 S)")
    df = res.to_dataframe()
    assert df.index.names == ["run", "t"] and len(df) == 2 * 4
    assert "conductance_S" in df.columns
    assert res.to_xarray() is res.dataset


def test_result_reprs_are_one_short_line_and_tables_have_named_axes():
    # docs/api-conventions.md, section 5: a repr never prints a whole array
    from condperc import labdata

    model = labdata.demo_model()
    curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
                                    noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    fit = labdata.fit(curve, model)
    h = random_bond_history(4, 5, rng=0)
    for obj in (h.contacts, model, curve, fit, labdata.fit_background(curve, model),
                labdata.predict(model, etch_rate="2 nm/s", v0="50 nm")):
        text = repr(obj)
        assert "\n" not in text and len(text) < 200 and "array(" not in text, text
    assert repr(curve) == "LabCurve(no file, 120 points, t = 0..1800 s)"
    assert repr(cp.Contacts.empty()) == "Contacts(0 contacts)"
    assert curve.to_dataframe().columns.tolist() == ["time_s", "current_A"]
    table = model.to_dataframe()
    assert table.index.name == "t" and len(table) == 13
    np.testing.assert_array_equal(table["mean_A"].to_numpy(), model.mean_A)


def test_fit_reprs_give_the_estimates_with_their_errors():
    from condperc import scaling

    t = np.arange(1.0, 14.0)
    fit = scaling.fit_onset(t, 0.01 * np.clip(t - 4, 0, None) ** 2.8)
    assert repr(fit).startswith("OnsetFit(t_c = 4 ± ") and "x = 2.8 ± " in repr(fit)
    assert repr(scaling.scaling_relations(2.1, 0.57)) == (
        "ScalingRelations(beta = 2.1, gamma = 0.57: Delta = 2.67, alpha = -2.77, nu = 2.385, "
        "delta = 1.271)")
