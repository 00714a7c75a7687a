"""Solver options beyond ``simulate_etch``: saved with a run, through the experiment and CLI."""

import json

import numpy as np
import pytest

import condperc as cp
from condperc import ParameterError
from condperc.cli.main import main
from condperc.experiment import run_one
from condperc.mechanics import MechanicsOptions

PARAMS = cp.preset("paper", rows=4, cols=4, boundary="free", t_max=3)
HALF = MechanicsOptions(sliding_trust=0.25)


def test_from_dict_parses_strings_and_refuses_unknown_names():
    assert MechanicsOptions.from_dict({"sliding_trust": "0.25", "max_iterations": "4000"}) == (
        MechanicsOptions(sliding_trust=0.25, max_iterations=4000))
    with pytest.raises(ParameterError, match="trust: not a mechanics option"):
        MechanicsOptions.from_dict({"trust": 1})
    with pytest.raises(ParameterError, match="max_iterations: must be an integer"):
        MechanicsOptions.from_dict({"max_iterations": "2.5"})


def test_json_round_trip_and_defaults_for_missing_fields():
    assert MechanicsOptions.from_json(HALF.to_json()) == HALF
    # a record from before the damping bound and the Hessian's margin existed
    # was made without them (every listed pair in the pattern)
    assert MechanicsOptions.from_json("{}") == MechanicsOptions(
        sliding_bound_start=0.0, hessian_margin=1e9, pivot_regions=False, settle_step=0.0)
    assert MechanicsOptions.from_json(
        '{"sliding_bound_start": 0.25, "hessian_margin": 0.5, "pivot_regions": true,'
        ' "settle_step": 1e-5}') == MechanicsOptions()
    with pytest.raises(ParameterError, match="not a JSON object"):
        MechanicsOptions.from_json("[1, 2]")


def test_boolean_fields_take_booleans_and_their_spellings():
    assert MechanicsOptions.from_dict({"pivot_regions": "false"}).pivot_regions is False
    assert MechanicsOptions.from_dict({"pivot_regions": "1"}).pivot_regions is True
    assert MechanicsOptions(pivot_regions=np.bool_(False)).pivot_regions is False
    with pytest.raises(ParameterError, match="pivot_regions: must be true or false"):
        MechanicsOptions.from_dict({"pivot_regions": "maybe"})
    with pytest.raises(ParameterError, match="pivot_regions: must be True or False"):
        MechanicsOptions(pivot_regions=1)


def test_run_records_its_options_and_the_file_keeps_them(tmp_path):
    run = cp.simulate_etch(PARAMS, rng=2, options=HALF)
    assert run.options == HALF
    run.save(tmp_path / "run.npz")
    assert cp.load_run(tmp_path / "run.npz").options == HALF
    assert cp.simulate_etch(PARAMS, rng=2).options == MechanicsOptions()


def test_file_without_options_loads_with_the_defaults(tmp_path):
    # files written before runs carried their options hold no options_json
    run = cp.simulate_etch(PARAMS, rng=2)
    run.save(tmp_path / "run.npz")
    with np.load(tmp_path / "run.npz") as z:
        arrays = {k: z[k] for k in z.files if k != "options_json"}
    np.savez(tmp_path / "old.npz", **arrays)
    assert cp.load_run(tmp_path / "old.npz").options == MechanicsOptions()


def test_run_one_passes_the_options_to_the_etch():
    # the same run relaxed with another trust radius: bit-identical to simulate_etch's
    rec = run_one(PARAMS, k=0, rng=3, mechanics_options=HALF)
    direct = cp.simulate_etch(PARAMS, rng=np.random.default_rng(np.random.SeedSequence(3)),
                              options=HALF)
    assert rec.run.options == HALF
    np.testing.assert_array_equal(rec.run.displacements, direct.displacements)


def test_experiment_records_the_options_and_refuses_to_mix_them(tmp_path):
    out = tmp_path / "exp"
    res = cp.run_experiment(PARAMS, runs=2, rng=1, out=out, mechanics_options=HALF)
    assert MechanicsOptions.from_json(res.dataset.attrs["mechanics_options"]) == HALF
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["identity"]["mechanics_options"]["sliding_trust"] == 0.25
    with pytest.raises(cp.CondpercError, match="the defaults now"):
        cp.run_experiment(PARAMS, runs=2, rng=1, out=out)
    with pytest.raises(cp.CondpercError, match=r"sliding_trust = 0\.25 there, 0\.3 now"):
        cp.run_experiment(PARAMS, runs=2, rng=1, out=out,
                          mechanics_options=MechanicsOptions(sliding_trust=0.3))
    cp.run_experiment(PARAMS, runs=2, rng=1, out=out, mechanics_options=HALF)  # resumes
    with pytest.raises(ParameterError, match="mechanics_options: expected"):
        cp.run_experiment(PARAMS, runs=1, rng=1, mechanics_options={"sliding_trust": 0.25})


def test_default_options_keep_the_identity_of_a_folder_without_them(tmp_path):
    out = tmp_path / "exp"
    cp.run_experiment(PARAMS, runs=1, rng=1, out=out)
    assert "mechanics_options" not in json.loads((out / "manifest.json").read_text())["identity"]
    cp.run_experiment(PARAMS, runs=1, rng=1, out=out, mechanics_options=MechanicsOptions())


def test_cli_run_takes_mechanics_options(tmp_path, capsys):
    out = tmp_path / "cli"
    argv = ["run", "--set", "rows=4", "--set", "cols=4", "--set", "boundary=free",
            "--set", "t_max=3", "--runs", "1", "--quiet", "--no-figures", "--out", str(out),
            "--mechanics", "sliding_trust=0.25"]
    assert main(argv) == 0
    assert cp.load_run(out / "contacts" / "run-00000.npz").options == HALF


def test_tension_limit_bounds_the_contact_multipliers():
    # with the multipliers clipped to nothing, the contact springs alone carry
    # the contact forces and the contacts sit further from D0 (force / k_c)
    # than with the augmented-Lagrangian multipliers (default limit 0.1 g0,
    # 500 times the largest multiplier of normal runs)
    params = cp.preset("paper", rows=6, cols=6, t_max=8)

    def worst_offset(options):
        run = cp.simulate_etch(params, rng=1, options=options)
        x, e = run.tip_positions(8.0), run.edges(8.0)
        gaps = np.linalg.norm(x[e[:, 0]] - x[e[:, 1]], axis=1) - 2 * params.radius
        assert run.converged.all() and len(e) > 0
        return float(np.abs(gaps - params.contact_distance).max())

    # with contacts 100x softer than the default (1e8), so that force / k_c
    # stands out of the rounding of the positions (with 1e10 both are 4e-19 m)
    soft = MechanicsOptions(contact_stiffness=1e8)
    default = worst_offset(soft)
    clipped = worst_offset(soft.replace(tension_limit=1e-9))
    assert clipped > 2 * default
    assert clipped < 1e-12  # still far inside the model's 1e-3 nm
    with pytest.raises(ParameterError, match="tension_limit: must be a positive number"):
        MechanicsOptions(tension_limit=0)
