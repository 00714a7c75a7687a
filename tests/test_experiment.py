"""The virtual etch experiment: output contract, invariants, seeding, resume."""

import filecmp
import shutil

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from _shared import FREE_EXPERIMENT, FREE_EXPERIMENT_RUNS, FREE_EXPERIMENT_SEED

import condperc as cp
from condperc.experiment import wilson_interval

# one xdist worker runs this module, tests/test_plotting.py and test_report.py (pytest
# --dist loadgroup), so their shared experiment (tests/conftest.py) is computed once
pytestmark = pytest.mark.xdist_group("experiment")

PARAMS = cp.preset("paper", **FREE_EXPERIMENT)
RUNS, SEED = FREE_EXPERIMENT_RUNS, FREE_EXPERIMENT_SEED


@pytest.fixture(scope="module")
def experiment(free_experiment):
    return free_experiment


def test_output_files_follow_the_contract(experiment):
    _, out = experiment
    names = {p.name for p in out.iterdir()}
    assert {"summary.csv", "runs.nc", "params.toml", "contacts", "figures", "manifest.json",
            "runs"} <= names
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary.columns[:13]) == [
        "t", "p_span", "p_span_low", "p_span_high", "p_contact", "mean_size",
        "largest_fraction", "strength", "conductance_mean_S", "conductance_std_S",
        "current_mean_A", "current_std_A", "runs"]
    # sheet conductance, S/sq: G (cols - 1) / rows = G 4 / 8 for the bus bars; the
    # exposed length v0 t; no etch_rate here, so no time_s column
    assert list(summary.columns[13:]) == ["sheet_conductance_mean_S_sq",
                                          "sheet_conductance_std_S_sq", "exposed_length_nm"]
    np.testing.assert_allclose(summary["sheet_conductance_mean_S_sq"],
                               summary["conductance_mean_S"] * 4 / 8, rtol=1e-9, atol=0)
    with xr.open_dataset(out / "runs.nc") as ds:
        # t_step: every etch step dt to the last snapshot, and the snapshots
        steps = cp.circuit.etch_steps(PARAMS.dt, ds["t"].values)
        assert dict(ds.sizes) == {"run": RUNS, "t": 16, "size_bin": 6, "t_step": steps.size}
        for var in ("spans", "p_contact", "mean_size", "largest", "strength", "conductance_S",
                    "current_A"):
            assert ds[var].dims == ("run", "t")
        # G sampled at every etch step; at the snapshots it is conductance_S
        assert ds["conductance_steps_S"].dims == ("run", "t_step")
        np.testing.assert_array_equal(ds["t_step"].values, steps)
        at = np.searchsorted(steps, ds["t"].values)
        np.testing.assert_array_equal(ds["conductance_steps_S"].values[:, at],
                                      ds["conductance_S"].values)
        np.testing.assert_array_equal(ds["sheet_conductance_S_sq"].values,
                                      ds["conductance_S"].values * 4 / 8)
        assert ds["sheet_conductance_S_sq"].attrs["units"] == "S/sq"
        assert ds.attrs["contact_resistance_median_ohm"] == 100.0
        assert ds.attrs["seed"] == str(SEED)
        assert ds.attrs["param_rows"] == 8 and ds.attrs["param_boundary"] == "free"
        assert ds.attrs["condperc_version"] == cp.__version__
    assert sorted(p.name for p in (out / "contacts").iterdir()) == [
        f"run-{k:05d}.npz" for k in range(RUNS)]
    assert cp.load_params(out / "params.toml") == PARAMS
    figures = {p.name for p in (out / "figures").iterdir()}
    # a PNG and a PDF of each; the current map because this array conducts
    stems = ("p_span", "conductance", "snapshots", "cluster_sizes", "current_map")
    assert figures == {f"{s}.{ext}" for s in stems for ext in ("png", "pdf")} | (
        {"etch.gif", "etch.mp4"} if shutil.which("ffmpeg") else {"etch.gif"})
    assert not list(out.rglob(".*.tmp*"))  # no temporary file left


def test_the_array_spans_within_the_etch(experiment):
    result, _ = experiment
    p = result.summary["p_span"].to_numpy()
    assert p[0] == 0 and p[-1] == 1  # both regimes present, so the invariants below bite


def test_conductance_is_positive_exactly_when_a_cluster_spans(experiment):
    ds = experiment[0].dataset
    np.testing.assert_array_equal(ds["conductance_S"].values > 0, ds["spans"].values == 1)


def test_conductance_never_decreases(experiment):
    # Rayleigh monotonicity: adding conductances never lowers G.
    g = experiment[0].dataset["conductance_S"].values
    assert np.all(np.diff(g, axis=1) >= -1e-12 * g.max())


def test_current_is_bias_times_conductance(experiment):
    ds = experiment[0].dataset
    np.testing.assert_allclose(ds["current_A"].values,
                               PARAMS.bias_voltage * ds["conductance_S"].values, rtol=1e-15)


def test_stored_runs_match_the_dataset(experiment):
    from condperc.percolation import history_stats

    result, out = experiment
    for k in range(RUNS):
        run = cp.load_run(out / "contacts" / f"run-{k:05d}.npz")
        stats = history_stats(run, result.times)
        np.testing.assert_array_equal(stats.largest, result.dataset["largest"].values[k])
        np.testing.assert_array_equal(stats.p_contact, result.dataset["p_contact"].values[k])


def test_size_fractions_sum_to_one(experiment):
    frac = experiment[0].dataset["size_fraction"].values
    np.testing.assert_allclose(frac.sum(axis=2), 1.0, rtol=1e-12)


def test_wilson_interval_textbook_values():
    # 5 successes in 10 trials, 95 %: (0.2366, 0.7634) (Wilson 1927; e.g. Agresti & Coull 1998)
    ci = wilson_interval(5, 10)
    assert ci.low == pytest.approx(0.2366, abs=1e-4)
    assert ci.high == pytest.approx(0.7634, abs=1e-4)
    assert ci.level == pytest.approx(0.95, abs=1e-9)  # erf(1.96 / sqrt 2)
    # 0 of 4: the upper bound is z^2 / (n + z^2) = 0.4899
    ci = wilson_interval(0, 4)
    assert ci.low == pytest.approx(0.0, abs=1e-15) and ci.high == pytest.approx(0.48989, abs=1e-4)
    # the result was a (low, high) tuple: unpacking it works for one release, and warns
    with pytest.warns(DeprecationWarning, match=r"unpacking wilson_interval\(\)"):
        lo, hi = wilson_interval(5, 10)
    assert (lo, hi) == (pytest.approx(0.2366, abs=1e-4), pytest.approx(0.7634, abs=1e-4))
    with pytest.warns(DeprecationWarning, match=r"indexing wilson_interval\(\)"):
        assert wilson_interval(0, 4)[1] == pytest.approx(0.48989, abs=1e-4)


def test_summary_is_the_mean_of_the_runs(experiment):
    result, _ = experiment
    ds, s = result.dataset, result.summary
    np.testing.assert_allclose(s["p_span"], ds["spans"].values.mean(axis=0))
    np.testing.assert_allclose(s["conductance_std_S"], ds["conductance_S"].values.std(axis=0,
                                                                                      ddof=1))
    ci = wilson_interval(ds["spans"].values.sum(axis=0), RUNS)
    np.testing.assert_allclose(s["p_span_low"], ci.low)
    np.testing.assert_allclose(s["p_span_high"], ci.high)


@pytest.fixture(scope="module")
def first_two():
    """An ensemble of 2 runs with the experiment's parameters and seed, in memory."""
    return cp.run_experiment(PARAMS, runs=2, rng=SEED, progress=False)


def test_run_k_depends_only_on_seed_and_k(experiment, first_two):
    # SeedSequence(seed).spawn(runs)[k]: a smaller ensemble repeats the first runs exactly
    result, _ = experiment
    small = first_two
    for var in ("conductance_S", "p_contact", "largest"):
        np.testing.assert_array_equal(small.dataset[var].values,
                                      result.dataset[var].values[:2])
    other = cp.run_experiment(PARAMS, runs=1, rng=SEED + 1, progress=False)
    assert not np.array_equal(other.dataset["p_contact"].values[0],
                              result.dataset["p_contact"].values[0])


def test_resume_gives_the_uninterrupted_result(experiment, tmp_path):
    result, out = experiment
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    # pretend runs 1 and 3 never finished, and a crash left a temporary file
    for k in (1, 3):
        (copy / "runs" / f"run-{k:05d}.npz").unlink()
    (copy / "runs" / ".run-00001.npz.abc.tmp.npz").write_bytes(b"partial")
    for name in ("summary.csv", "runs.nc"):
        (copy / name).unlink()
    resumed = cp.run_experiment(PARAMS, runs=RUNS, rng=SEED, out=copy, progress=False,
                                figures=False)
    xr.testing.assert_identical(resumed.dataset, result.dataset)
    assert filecmp.cmp(copy / "summary.csv", out / "summary.csv", shallow=False)
    assert not list(copy.rglob(".*.tmp*"))


def test_refuses_a_folder_made_with_other_parameters(experiment, capsys):
    _, out = experiment
    before = sorted(p.name for p in out.rglob("*"))
    with pytest.raises(cp.CondpercError, match=r"other settings \(rows = 8 there, 9 now\)"):
        cp.run_experiment(PARAMS.replace(rows=9), runs=RUNS, rng=SEED, out=out, progress=False)
    with pytest.raises(cp.CondpercError, match=r"other settings \(seed differs\)"):
        cp.run_experiment(PARAMS, runs=RUNS, rng=SEED + 1, out=out, progress=False)
    assert sorted(p.name for p in out.rglob("*")) == before


def test_refuses_a_foreign_folder(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(cp.CondpercError, match="not a condperc output folder"):
        cp.run_experiment(PARAMS, runs=1, rng=1, out=tmp_path, progress=False)
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(runs=0), "runs: must be a positive integer"),
        (dict(runs=2.5), "runs: must be a positive integer"),
        (dict(runs=1, backend="xyce"), "backend: must be kirchhoff or ngspice"),
        (dict(runs=1, workers=0), "workers: must be a positive integer"),
        (dict(runs=1, times=[3, 2]), "times: must be strictly increasing"),
        (dict(runs=1, times=[0.5, 40]), r"times: must lie in \(0, t_max = 16\]"),
        (dict(runs=1, times=[]), "times: at least one snapshot time"),
        (dict(runs=1, rng=-3), "rng: the seed must be a non-negative integer"),
        (dict(runs=1, rng="1"), "rng: expected None, a non-negative integer"),
    ],
)
def test_bad_arguments(tmp_path, kwargs, message):
    with pytest.raises(cp.ParameterError, match=message):
        cp.run_experiment(PARAMS, out=tmp_path / "never", progress=False, **kwargs)
    assert not (tmp_path / "never").exists()


def test_a_generator_seeds_the_ensemble_and_the_result_records_its_root():
    # SPEC 7: a Generator is accepted; the root it gives is recorded, and
    # repeats the ensemble as an integer seed
    a = cp.run_experiment(PARAMS, runs=2, rng=np.random.default_rng(5), times=[1.0, 2.0])
    again = cp.run_experiment(PARAMS, runs=2, rng=np.random.default_rng(5), times=[1.0, 2.0])
    b = cp.run_experiment(PARAMS, runs=2, rng=a.rng, times=[1.0, 2.0])
    assert a.rng == again.rng
    xr.testing.assert_identical(a.dataset, b.dataset)
    assert isinstance(a.rng, int) and a.rng >= 0


def test_two_workers_give_the_serial_numbers(experiment):
    result, _ = experiment
    pooled = cp.run_experiment(PARAMS, runs=RUNS, rng=SEED, workers=2, progress=False)
    xr.testing.assert_identical(pooled.dataset, result.dataset)


def test_dask_local_cluster_gives_the_serial_numbers(experiment):
    distributed = pytest.importorskip("dask.distributed")
    result, _ = experiment
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        on_dask = cp.run_experiment(PARAMS, runs=RUNS, rng=SEED, client=client,
                                    progress=False)
    xr.testing.assert_identical(on_dask.dataset, result.dataset)


def test_random_contact_resistances_are_seeded_per_run(experiment):
    # The resistance draws come from their own stream (circuit_seed), so they are
    # reproducible and leave the mechanics untouched.
    result, _ = experiment
    params = PARAMS.replace(contact_resistance_model="lognormal", contact_resistance_sigma=1.0)
    # (run 0, which spans from t = 11 on)
    a = cp.run_experiment(params, runs=1, rng=SEED, progress=False)
    b = cp.run_experiment(params, runs=1, rng=SEED, progress=False)
    np.testing.assert_array_equal(a.dataset["conductance_S"], b.dataset["conductance_S"])
    np.testing.assert_array_equal(a.dataset["p_contact"], result.dataset["p_contact"][:1])
    spans = a.dataset["spans"].values == 1
    assert spans.any()
    assert not np.allclose(a.dataset["conductance_S"].values[spans],
                           result.dataset["conductance_S"].values[:1][spans])


def test_outputs_have_the_permissions_of_ordinary_files(experiment):
    import os

    _, out = experiment
    umask = os.umask(0)
    os.umask(umask)
    for name in ("summary.csv", "runs.nc", "params.toml", "manifest.json"):
        assert (out / name).stat().st_mode & 0o777 == 0o666 & ~umask, name


def test_contact_files_have_ordinary_permissions(experiment):
    import os

    _, out = experiment
    umask = os.umask(0)
    os.umask(umask)
    for path in (out / "contacts").iterdir():
        assert path.stat().st_mode & 0o777 == 0o666 & ~umask, path.name


def test_run_files_reach_the_disk_before_they_count(tmp_path, monkeypatch):
    # a run's stats file marks it finished, so it (and its contacts before it)
    # must be on disk, not only in the page cache, when it is renamed into
    # place: a power cut after the rename must not leave an empty "finished" run
    import os

    from condperc import _io

    synced, renamed = [], []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(_io.os, "fsync", lambda fd: (synced.append(os.readlink(
        f"/proc/self/fd/{fd}")), real_fsync(fd))[1])
    monkeypatch.setattr(_io.os, "replace", lambda a, b: (renamed.append((str(a), str(b))),
                                                         real_replace(a, b))[1])
    cp.run_experiment(PARAMS, runs=2, rng=SEED, out=tmp_path / "out", progress=False)
    for kind in ("contacts", "runs"):
        for k in range(2):
            final = str(tmp_path / "out" / kind / f"run-{k:05d}.npz")
            tmps = [a for a, b in renamed if b == final]
            assert len(tmps) == 1, final
            assert tmps[0] in synced, final


@pytest.mark.ngspice
def test_ngspice_backend_gives_the_kirchhoff_numbers(experiment):
    # the backends agree to 1e-9 relative; here inside whole experiments
    result, _ = experiment
    ng = cp.run_experiment(PARAMS, runs=2, rng=SEED, backend="ngspice", progress=False)
    g_ng = ng.dataset["conductance_S"].values
    g_ki = result.dataset["conductance_S"].values[:2]
    np.testing.assert_array_equal(g_ng == 0, g_ki == 0)
    np.testing.assert_allclose(g_ng, g_ki, rtol=1e-9, atol=0)
    assert ng.dataset.attrs["backend"] == "ngspice"


@pytest.mark.parametrize("threshold, shown", [(0, True), (10**9, False)])
def test_large_arrays_show_the_etch_steps(monkeypatch, capsys, threshold, shown):
    # serial runs on arrays of STEP_PROGRESS_MIN wires or more (hours at 10^6
    # wires) also show each etch's progress over its 320 steps (t_max 16, dt 0.05)
    from condperc.experiment import _scheduler

    monkeypatch.setattr(_scheduler, "STEP_PROGRESS_MIN", threshold)
    cp.run_experiment(PARAMS, runs=1, rng=SEED, progress=True)
    err = capsys.readouterr().err
    assert "etch runs" in err
    assert ("320/320" in err) is shown


def test_an_interrupted_etch_resumes_inside_the_run(tmp_path, monkeypatch, first_two):
    # a run of hours (10^6 wires) keeps its etch's state in runs/run-K.etch.npz:
    # interrupted in the middle of run 0 (step 150 of 320), the experiment run
    # again goes on from there and ends with the uninterrupted numbers (first_two)
    from condperc.experiment import _task
    from condperc.mechanics import _run

    monkeypatch.setattr(_task, "CHECKPOINT_INTERVAL", 0.0)  # a checkpoint every step
    whole = first_two
    original, calls = _run._advance, []

    def advance(*args, **kwargs):
        calls.append(1)
        if len(calls) == 151 and interrupt:
            raise KeyboardInterrupt
        return original(*args, **kwargs)

    monkeypatch.setattr(_run, "_advance", advance)
    out = tmp_path / "out"
    interrupt = True
    with pytest.raises(KeyboardInterrupt):
        cp.run_experiment(PARAMS, runs=2, rng=SEED, out=out, progress=False)
    assert (out / "runs" / "run-00000.etch.npz").exists()
    interrupt, calls[:] = False, []
    resumed = cp.run_experiment(PARAMS, runs=2, rng=SEED, out=out, progress=False)
    assert len(calls) == (320 - 150) + 320  # run 0 from its checkpoint, run 1 whole
    xr.testing.assert_identical(resumed.dataset, whole.dataset)
    assert not list(out.rglob("*.etch.npz")) and not list(out.rglob(".*.tmp*"))


def test_the_old_seed_name_warns_and_still_answers(experiment):
    # ExperimentResult.seed was renamed rng (docs/api-conventions.md): one release of warnings
    result, _ = experiment
    with pytest.warns(DeprecationWarning, match=r"ExperimentResult.seed is deprecated.*use "
                                                r"ExperimentResult.rng"):
        assert result.seed == result.rng == SEED
    with pytest.warns(DeprecationWarning, match=r"ExperimentResult\(seed=...\)"):
        old = cp.ExperimentResult(result.params, seed=7, times=result.times,
                                  dataset=result.dataset, summary=result.summary)
    assert old.rng == 7


def test_run_one_takes_keywords_and_warns_for_the_old_positional_form():
    params = PARAMS.replace(t_max=3.0)
    seed = np.random.SeedSequence(11)
    new = cp.experiment.run_one(params, k=2, rng=seed, times=[2.0, 3.0])
    with pytest.warns(DeprecationWarning, match="positional options"):
        old = cp.experiment.run_one(params, seed, [2.0, 3.0], 2)
    with pytest.warns(DeprecationWarning, match=r"run_one\(seed=...\)"):
        aliased = cp.experiment.run_one(params, k=2, seed=seed, times=[2.0, 3.0])
    assert new.k == old.k == aliased.k == 2
    for name in new.values:
        np.testing.assert_array_equal(old.values[name], new.values[name])
        np.testing.assert_array_equal(aliased.values[name], new.values[name])
    with pytest.raises(cp.ParameterError, match="k: must be a non-negative run index"):
        cp.experiment.run_one(params, rng=1, times=[2.0])


def test_library_calls_are_silent_and_draw_nothing_by_default(tmp_path, capfd):
    # progress=False and figures=False unless asked (the CLI asks for both)
    params = PARAMS.replace(t_max=2.0)
    cp.run_experiment(params, runs=1, rng=1, out=tmp_path / "out")
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    assert list((tmp_path / "out" / "figures").iterdir()) == []
    assert (tmp_path / "out" / "summary.csv").is_file()
