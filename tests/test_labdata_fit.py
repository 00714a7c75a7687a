"""The model curve, the robust fit of (τ, t0, a), predictions from an etch rate, figures."""

import json
import types

import numpy as np
import pandas as pd
import pytest

from condperc import IllPosedFitError, InputFileError, ParameterError, labdata, preset, save_params
from condperc.labdata import LabCurve, ModelCurve, ScaledModel

# The true scales of the synthetic lab curves: 2 min per etch-time unit, the
# etch starting 1 min into the recording, a lab current 2.5x the model's.
TRUE = {"time_scale_s": 120.0, "time_offset_s": 60.0, "current_scale": 2.5}
TIMES = np.linspace(0.0, 1800.0, 240)


@pytest.fixture(scope="module")
def model():
    return labdata.demo_model()


def synth(model, noise_rel, seed, **kw):
    """A SYNTHETIC lab curve with the TRUE scales; noise relative to the saturation."""
    scales = {**TRUE, **kw}
    noise = noise_rel * abs(scales["current_scale"]) * model.mean_A.max()
    return labdata.synthetic_curve(model, times_s=TIMES, noise_A=noise, rng=seed, **scales)


def estimates(result):
    est = np.array([result.time_scale_s, result.time_offset_s, result.current_scale])
    err = np.array([result.time_scale_s_err, result.time_offset_s_err,
                    result.current_scale_err])
    return est, err


TRUE_VEC = np.array([TRUE["time_scale_s"], TRUE["time_offset_s"], TRUE["current_scale"]])


# ---------------------------------------------------------------- the model curve

def test_model_curve_interpolation(model):
    # PCHIP passes through the knots exactly, is identically zero over a run of
    # zero knots (t = 1..4 in the demo model), never overshoots between
    # monotone knots, and is held at its end values outside [1, 13].
    np.testing.assert_allclose(model.mean(model.t), model.mean_A, rtol=1e-14, atol=0)
    assert np.all(model.mean(np.linspace(0.0, 4.0, 101)) == 0.0)
    u = np.linspace(1.0, 13.0, 2001)
    assert np.all(np.diff(model.mean(u)) >= 0)
    assert model.mean(20.0) == model.mean_A[-1] and model.mean(-3.0) == 0.0
    assert model.mean_derivative(20.0) == 0.0
    # derivative against a central difference of the interpolant itself
    h = 1e-6
    np.testing.assert_allclose(model.mean_derivative(7.3),
                               (model.mean(7.3 + h) - model.mean(7.3 - h)) / (2 * h), rtol=1e-6)
    assert model.onset == 4.0  # last zero snapshot of x = max(t - 4, 0) / 3
    lo, hi = model.band_edges(model.t)
    np.testing.assert_allclose(hi, 1.3 * model.mean_A, rtol=1e-14)  # mean ± 0.3 mean
    np.testing.assert_allclose(lo, 0.7 * model.mean_A, rtol=1e-14)


def _fake_result(n_runs=11):
    """An ExperimentResult-like object: run k carries k * f(t), so the 10 % and 90 %
    percentiles over 11 runs (numpy's linear rule, index 0.1 * 10 = 1 and 9) are exactly
    1 * f and 9 * f, and the mean is 5 * f."""
    import xarray as xr

    t = np.arange(1.0, 14.0)
    f = 1e-4 * np.maximum(t - 4.0, 0.0)
    runs = np.arange(n_runs)[:, None] * f[None, :]
    ds = xr.Dataset({"current_A": (("run", "t"), runs)}, coords={"run": np.arange(n_runs),
                                                                 "t": t})
    summary = pd.DataFrame({"t": t, "current_mean_A": runs.mean(0),
                            "current_std_A": runs.std(0, ddof=1),
                            "runs": np.full(t.size, n_runs)})
    return types.SimpleNamespace(summary=summary, dataset=ds, params=preset("paper")), f


def test_model_from_result_uses_10_90_percent_band():
    result, f = _fake_result()
    model = ModelCurve.from_result(result)
    np.testing.assert_allclose(model.low_A, 1 * f, rtol=1e-13, atol=1e-20)
    np.testing.assert_allclose(model.high_A, 9 * f, rtol=1e-13, atol=1e-20)
    np.testing.assert_allclose(model.mean_A, 5 * f, rtol=1e-13, atol=1e-20)
    assert model.band == "10-90 % of runs" and model.runs == 11
    assert model.v0 == preset("paper").v0
    std = ModelCurve.from_result(result, band="std", band_k=2.0)
    np.testing.assert_allclose(std.high_A, std.mean_A + 2 * std.std_A, rtol=1e-14)
    assert std.band == "mean ± 2 std"


def test_model_from_folder(tmp_path):
    result, f = _fake_result()
    result.summary.to_csv(tmp_path / "summary.csv", index=False)
    result.dataset.to_netcdf(tmp_path / "runs.nc")
    save_params(result.params, tmp_path / "params.toml")
    model = labdata.as_model(tmp_path)
    np.testing.assert_allclose(model.high_A, 9 * f, rtol=1e-12, atol=1e-20)
    assert model.v0 == pytest.approx(preset("paper").v0, rel=1e-15)
    # without runs.nc: mean ± 1 std, clipped at zero
    (tmp_path / "runs.nc").unlink()
    model = labdata.as_model(str(tmp_path))
    assert model.band == "mean ± 1 std"
    np.testing.assert_allclose(model.low_A, np.maximum(model.mean_A - model.std_A, 0))


def test_model_input_errors(tmp_path):
    with pytest.raises(InputFileError, match="no such result folder"):
        ModelCurve.from_folder(tmp_path / "absent")
    with pytest.raises(InputFileError, match=r"summary\.csv: no such file"):
        ModelCurve.from_folder(tmp_path)
    pd.DataFrame({"t": [1.0, 2.0], "current_mean_A": [0.0, 1.0]}).to_csv(
        tmp_path / "summary.csv", index=False)
    with pytest.raises(InputFileError, match="no 'current_std_A' column"):
        ModelCurve.from_folder(tmp_path)
    with pytest.raises(InputFileError, match="strictly increasing"):
        ModelCurve.from_summary({"t": [1, 1, 2], "current_mean_A": [0, 1, 2],
                                 "current_std_A": [0, 0, 0]})
    with pytest.raises(ParameterError, match="model: expected"):
        labdata.as_model(42)
    table = {"t": [1.0, 2.0], "current_mean_A": [0.0, 1.0], "current_std_A": [0.0, 0.1]}
    with pytest.raises(ParameterError, match="band: must be one of"):
        labdata.as_model(table, band="iqr")
    with pytest.raises(ParameterError, match="needs the per-run currents"):
        labdata.as_model(table, band="percentile")


# ---------------------------------------------------------------- recovery

def test_noise_free_curve_is_recovered_exactly(model):
    # With no noise the model reproduces the data exactly at the true scales,
    # so the least-squares minimum is there (to the solver's tolerance).
    result = labdata.fit(synth(model, 0.0, 0), model)
    est, _ = estimates(result)
    np.testing.assert_allclose(est, TRUE_VEC, rtol=1e-6)
    assert result.r_squared == pytest.approx(1.0, abs=1e-10)
    assert result.outside_band == ()


NOISES = (0.005, 0.02, 0.08)
SEEDS = (11, 12, 13, 14)


@pytest.fixture(scope="module")
def recovery(model):
    out = {}
    for level, noise in enumerate(NOISES):
        for seed in SEEDS:  # an independent noise realisation for every fit
            out[noise, seed] = labdata.fit(synth(model, noise, seed + 100 * level), model)
    return out


@pytest.mark.parametrize("noise", NOISES)
@pytest.mark.parametrize("seed", SEEDS)
def test_recovers_known_scales_within_three_sigma(recovery, noise, seed):
    # |estimate - truth| < 3 sigma: with well-calibrated errors each check fails
    # with probability 0.27 %; the seeds are fixed, so the outcome is reproducible.
    est, err = estimates(recovery[noise, seed])
    assert np.all(np.abs(est - TRUE_VEC) < 3 * err), (est, err)
    assert recovery[noise, seed].n_points == TIMES.size


def test_errors_are_calibrated_and_shrink_with_the_noise(recovery):
    errs = {n: np.mean([estimates(recovery[n, s])[1] for s in SEEDS], axis=0) for n in NOISES}
    # Linearised least squares: the standard errors scale linearly with the noise
    # sigma, so a 4x smaller noise gives 4x smaller errors (within 25 %).
    for big, small in zip(NOISES[1:], NOISES[:-1], strict=True):
        np.testing.assert_allclose(errs[small] / errs[big], small / big, rtol=0.25)
    # z-scores across the 12 independent fits: mean z^2 is chi^2_12 / 12 per parameter,
    # whose 0.1 % and 99.9 % quantiles are 0.27 and 2.7.
    z2 = np.mean([((estimates(r)[0] - TRUE_VEC) / estimates(r)[1]) ** 2
                  for r in recovery.values()], axis=0)
    assert np.all((z2 > 0.27) & (z2 < 2.7)), z2


@pytest.mark.parametrize(("time_unit", "current_unit", "sep"), [
    ("min", "nA", ","), ("s", "A", "\t"), ("ms", "uA", " "), ("h", "pA", ";")])
def test_recovery_through_files_in_several_units(tmp_path, model, time_unit, current_unit,
                                                 sep):
    # The model is in amperes (about 1 mA saturating); scale it so the lab current
    # is 2.5 mA: any spelling of units must give back the same SI scales.
    curve = synth(model, 0.02, 5)
    path = labdata.write_curve(curve, tmp_path / "lab.txt", time_unit=time_unit,
                               current_unit=current_unit, delimiter=sep)
    back = labdata.read_curve(path)
    assert back.units == (time_unit, current_unit) and back.is_synthetic
    est, err = estimates(labdata.fit(back, model))
    assert np.all(np.abs(est - TRUE_VEC) < 3 * err), (est, err)


@pytest.mark.parametrize("times", [
    np.linspace(0.0, 900.0, 120),    # recording stopped at mid-rise (no saturation seen)
    np.linspace(700.0, 1800.0, 150),  # recording started after the onset (no baseline)
    np.linspace(0.0, 1800.0, 8),     # only 8 points
    np.linspace(0.0, 6000.0, 400),   # a long tail past the model's last snapshot
], ids=["truncated", "late-start", "sparse", "long-tail"])
def test_recovery_from_partial_recordings(model, times):
    curve = labdata.synthetic_curve(model, times_s=times, noise_A=0.02 * 2.5e-3, rng=1,
                                    **TRUE)
    est, err = estimates(labdata.fit(curve, model))
    assert np.all(np.abs(est - TRUE_VEC) < 3 * err), (est, err)


def test_a_long_curve_starts_on_every_kth_point_and_ends_on_all(model, monkeypatch):
    # 30,000 points over 3 x 10,000 per start: the starts see every 3rd point, the
    # polish all of them, so the result is the full fit's (to the solver's tolerance)
    from condperc.labdata import _fit

    noise = 0.02 * TRUE["current_scale"] * model.mean_A.max()
    curve = labdata.synthetic_curve(model, times_s=np.linspace(0.0, 1800.0, 30_000),
                                    noise_A=noise, rng=8, **TRUE)
    monkeypatch.setattr(_fit, "MAX_START_POINTS", 10_000)
    thinned = labdata.fit(curve, model)
    monkeypatch.setattr(_fit, "MAX_START_POINTS", 10**9)
    full = labdata.fit(curve, model)
    est, err = estimates(thinned)
    np.testing.assert_allclose(est, estimates(full)[0], rtol=1e-6)
    np.testing.assert_allclose(err, estimates(full)[1], rtol=1e-4)
    assert np.all(np.abs(est - TRUE_VEC) < 3 * err)  # and both recover the truth
    assert thinned.n_points == 30_000


def test_robust_loss_resists_outliers(model):
    # 5 % of the points get a spike of 30x the noise: soft_l1 stays within
    # 3 sigma of the truth, plain least squares is pulled further away.
    noise = 0.01 * TRUE["current_scale"] * model.mean_A.max()
    curve = labdata.synthetic_curve(model, times_s=TIMES, noise_A=noise, rng=3,
                                    outlier_fraction=0.05, outlier_A=30 * noise, **TRUE)
    robust = labdata.fit(curve, model)
    plain = labdata.fit(curve, model, loss="linear")
    est, err = estimates(robust)
    assert np.all(np.abs(est - TRUE_VEC) < 3 * err), (est, err)
    assert abs(plain.current_scale - 2.5) > 2 * abs(robust.current_scale - 2.5)


def test_reversed_polarity_gives_negative_current_scale(model):
    result = labdata.fit(synth(model, 0.01, 2, current_scale=-2.5), model)
    est, err = estimates(result)
    truth = TRUE_VEC * [1, 1, -1]
    assert np.all(np.abs(est - truth) < 3 * err), (est, err)


def test_model_at_negative_bias(model):
    # The same curves with the model's current negated (a negative bias voltage):
    # the fit must find a = -2.5 to reproduce the same lab curve.
    neg = ModelCurve.from_summary({"t": model.t, "current_mean_A": -model.mean_A,
                                   "current_std_A": model.std_A})
    est, err = estimates(labdata.fit(synth(model, 0.01, 6), neg))
    truth = TRUE_VEC * [1, 1, -1]
    assert np.all(np.abs(est - truth) < 3 * err), (est, err)


def test_onset_detection():
    # Noise-free ramp: zero for t < 40 s, (t - 40) / 20 up to 1 at 60 s, then flat.
    # The rise is 1 (the 98 % quantile lies on the plateau), the threshold
    # max(5 sigma, 5 % of the rise) = 0.05, first exceeded at t = 42 s (i = 0.1) and
    # for the following points too.
    t = np.arange(100.0)
    i = np.clip((t - 40.0) / 20.0, 0.0, 1.0)
    assert labdata.estimate_noise(i) == 0.0  # second differences are zero but at 2 kinks
    assert labdata.lab_onset(LabCurve(t, i)) == 42.0
    # With noise of sigma 0.05 the threshold is 5 sigma = 0.25, crossed at 45 s + 1 s.
    assert labdata.lab_onset(LabCurve(t, i), noise_A=0.05) == 46.0


def test_noise_estimate_of_white_noise():
    # sigma = 1.4826 MAD(second differences) / sqrt(6) is consistent for Gaussian
    # white noise; with 20000 samples its relative standard error is about 1 %.
    rng = np.random.default_rng(7)
    x = np.linspace(0, 1, 20000) ** 2 + 0.3 * rng.standard_normal(20000)
    assert labdata.estimate_noise(x) == pytest.approx(0.3, rel=0.04)


def test_model_onset_and_fitted_onset(model):
    result = labdata.fit(synth(model, 0.0, 0), model)
    assert result.model_onset == 4.0  # the demo model is zero up to etch time 4
    # the detected lab onset lies after etch time 4, i.e. after t0 + 4 tau = 540 s
    assert 540.0 < result.lab_onset_s < 60.0 + 120.0 * 6.0


def test_band_exits_are_reported(model):
    # A 60 % excess over 900..1100 s, far above the band (mean ± 30 %) and the
    # noise (1 %): exactly the samples in that window are outside the band.
    curve = synth(model, 0.01, 4)
    i = curve.current_A.copy()
    window = (TIMES >= 900) & (TIMES <= 1100)
    i[window] *= 1.6
    bumped = LabCurve(curve.time_s, i, comments=curve.comments)
    result = labdata.fit(bumped, model)
    assert result.outside_band == ((TIMES[window][0], TIMES[window][-1]),)
    assert result.n_beyond_model > 0  # 0..1800 s maps beyond the model's 1..13 at both ends


def test_single_point_glitch_counts_only_with_min_run_1(model):
    # One sample at 1500 s doubled: far outside the band, but a single point.
    curve = synth(model, 0.01, 4)
    i = curve.current_A.copy()
    k = int(np.searchsorted(TIMES, 1500.0))
    i[k] *= 2.0
    glitch = LabCurve(curve.time_s, i)
    assert labdata.fit(glitch, model).outside_band == ()
    assert labdata.fit(glitch, model, min_run=1).outside_band == ((TIMES[k], TIMES[k]),)
    with pytest.raises(ParameterError, match="min_run"):
        labdata.fit(glitch, model, min_run=0)


# ---------------------------------------------------------------- predict

def test_predict_from_etch_rate(model):
    # tau = v0 / etch rate: 50 nm per unit at 2 nm/s is 25 s per unit.
    m = ModelCurve.from_summary({"t": model.t, "current_mean_A": model.mean_A,
                                 "current_std_A": model.std_A}, v0=50e-9)
    scaled = labdata.predict(m, etch_rate="2 nm/s", time_offset_s=30.0)
    assert scaled.time_scale_s == pytest.approx(25.0, rel=1e-15)
    t = np.linspace(0, 400, 50)
    np.testing.assert_allclose(scaled.current(t), m.mean((t - 30.0) / 25.0), rtol=1e-13)
    assert labdata.predict(m, etch_rate=2e-9).time_scale_s == pytest.approx(25.0, rel=1e-15)
    # a curve made with those scales scores R^2 = 1, inside the band everywhere
    curve = labdata.synthetic_curve(m, time_scale_s=25.0, time_offset_s=30.0,
                                    times_s=t, noise_A=0.0)
    scored = labdata.compare(curve, scaled)
    assert not scored.fitted and np.isnan(scored.time_scale_s_err)
    assert scored.r_squared == 1.0 and scored.outside_band == ()
    record = scored.to_dict()
    assert record["time_scale_s"] == pytest.approx(25.0, rel=1e-15)
    assert record["time_scale_s_err"] is None
    json.dumps(record, allow_nan=False)


def test_predict_errors(model):
    with pytest.raises(ParameterError, match="does not record v0"):
        labdata.predict(model, etch_rate=1e-9)
    with pytest.raises(ParameterError, match="etch_rate: must be positive"):
        labdata.predict(model, etch_rate=-1e-9, v0=50e-9)
    with pytest.raises(ParameterError, match="wrong dimension"):
        labdata.predict(model, etch_rate="2 nm", v0=50e-9)
    with pytest.raises(ParameterError, match="time_scale_s: must be positive"):
        ScaledModel(model, 0.0)


# ---------------------------------------------------------------- ill-posed fits, options

def test_flat_lab_curve_has_no_onset(model):
    rng = np.random.default_rng(0)
    flat = LabCurve(TIMES, 1e-6 + 1e-9 * rng.standard_normal(TIMES.size))
    with pytest.raises(IllPosedFitError, match="never rises clearly above its baseline"):
        labdata.fit(flat, model)


def test_model_that_never_conducts(model):
    zero = ModelCurve.from_summary({"t": model.t, "current_mean_A": 0 * model.t,
                                    "current_std_A": 0 * model.t})
    with pytest.raises(IllPosedFitError, match="zero at every etch time"):
        labdata.fit(synth(model, 0.01, 1), zero)


def test_bad_options(model):
    curve = synth(model, 0.01, 1)
    with pytest.raises(ParameterError, match="loss: must be one of"):
        labdata.fit(curve, model, loss="l3")
    with pytest.raises(ParameterError, match="noise_k"):
        labdata.fit(curve, model, noise_k=-1)
    with pytest.raises(ParameterError, match="curve: expected a LabCurve"):
        labdata.fit(np.zeros((5, 2)), model)


def test_fit_result_json(model):
    result = labdata.fit(synth(model, 0.02, 1), model)
    record = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    for key in ("time_scale_s", "time_scale_s_err", "time_offset_s", "time_offset_s_err",
                "current_scale", "current_scale_err", "r_squared", "n_points"):
        assert record[key] == pytest.approx(result.to_dict()[key], rel=0, abs=0)
    assert record["outside_band"] == [list(iv) for iv in result.outside_band]
    cov = np.array(record["covariance"])
    np.testing.assert_allclose(np.sqrt(np.diag(cov)), estimates(result)[1], rtol=1e-12)


# ---------------------------------------------------------------- figures

def test_figures_render(tmp_path, model, full_figures):
    from matplotlib.image import imread

    result = labdata.fit(synth(model, 0.02, 1), model)
    paths = labdata.save_figures(result, tmp_path / "fig")
    # two 8.5 cm panels and one, at 200 dpi (widths within the tight bounding box)
    for name, (lo, hi) in {"overlay.png": (1200, 1420), "residuals.png": (600, 720)}.items():
        p = paths[name]
        assert p.exists() and p.stat().st_size > 20_000
        img = imread(p)
        assert lo < img.shape[1] < hi
        assert img[..., :3].std() > 0.05  # not a blank canvas
        assert paths[name.replace(".png", ".pdf")].read_bytes().startswith(b"%PDF")
    assert not list((tmp_path / "fig").glob(".*.tmp"))  # no temporary left behind
    # the permissions of any file the user writes (umask applied), not mkstemp's 0o600
    reference = tmp_path / "reference.txt"
    reference.write_text("x")
    for p in paths.values():
        assert p.stat().st_mode & 0o777 == reference.stat().st_mode & 0o777
    fig = labdata.plot_overlay(result)
    assert fig.axes[0].get_title().startswith("SYNTHETIC data")


def test_the_old_bias_keyword_warns_and_gives_the_same_fit():
    # labdata.fit(bias_V=...) is bias_voltage= now (docs/api-conventions.md)
    model = labdata.demo_model()
    curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
                                    noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    new = labdata.fit(curve, model, bias_voltage=0.1)
    with pytest.warns(DeprecationWarning, match=r"fit\(bias_V=...\) is deprecated"):
        old = labdata.fit(curve, model, bias_V=0.1)
    assert old.time_scale_s == new.time_scale_s and old.lab_bias_V == new.lab_bias_V == 0.1
