"""Fits and scaling relations on synthetic data with known answers.

Each synthetic curve is generated from the model with stated parameters;
the fits must return them (exactly for noiseless data, within the reported
errors for noisy data).  Exact exponents: docs/references.md (β = 5/36,
γ = 43/18, ν = 4/3, α = -2/3, δ = 91/5, Δ = 91/36).
"""

import math

import numpy as np
import pytest
from scipy.stats import norm

import condperc as cp
from condperc.scaling import (
    fit_beta,
    fit_collapse,
    fit_gamma,
    fit_onset,
    fit_power_law,
    scaling_relations,
)


def onset_curve(t, t_c, x, a):
    return a * np.maximum(np.asarray(t) - t_c, 0.0) ** x


@pytest.mark.parametrize(
    ("t", "t_c", "x", "a"),
    [
        (np.linspace(0, 10, 41), 3.7, 2.3, 0.02),
        (np.arange(1.0, 14.0), 4.0, 2.8, 1e-3),  # the paper's t = 1..13, t_c = 4, x = 2.8
        (np.linspace(0.3, 0.8, 26), 0.5, 0.6, 1.5),  # x < 1: a cusp at t_c
    ],
)
def test_fit_onset_noiseless_recovers_parameters(t, t_c, x, a):
    P = onset_curve(t, t_c, x, a)
    rng = np.random.default_rng(0)
    perm = rng.permutation(t.size)  # input order does not matter
    f = fit_onset(t[perm], P[perm])
    assert f.t_c == pytest.approx(t_c, rel=1e-6)
    assert f.exponent == pytest.approx(x, rel=1e-6)
    assert f.amplitude == pytest.approx(a, rel=1e-5)
    # The last zero below the onset and every point above it.
    assert f.n_points == np.count_nonzero(t > t_c) + 1
    assert np.allclose(f(t), P, rtol=1e-6, atol=1e-12)


def test_fit_onset_noisy_ensemble_errors_are_calibrated():
    # A 500-run ensemble as in the paper: P_hat ~ Binomial(500, P)/500 with
    # P = 0.02 (t - 3.7)^2.3 capped at 1; fit the rise below P = 0.9 with
    # binomial errors, over 40 seeded replicas.  Calibrated errors: the
    # scatter of the estimates matches the reported errors (ratio within
    # 0.7-1.4), and the mean estimate is within one reported sigma of the
    # truth.  (t_c comes out slightly late, by about 0.7 sigma: P below the
    # ensemble's resolution 1/500 reads as 0.)
    t = np.linspace(0, 10, 41)
    P = np.minimum(onset_curve(t, 3.7, 2.3, 0.02), 1.0)
    rng = np.random.default_rng(42)
    runs = 500
    est = []
    for _ in range(40):
        Ph = rng.binomial(runs, P) / runs
        Pc = np.clip(Ph, 1 / runs, 1 - 1 / runs)
        f = fit_onset(t, Ph, sigma=np.sqrt(Pc * (1 - Pc) / runs), absolute_sigma=True, P_max=0.9)
        est.append((f.t_c, f.t_c_err, f.exponent, f.exponent_err))
    t_c, t_c_err, x, x_err = np.array(est).T
    for value, err, truth in ((t_c, t_c_err, 3.7), (x, x_err, 2.3)):
        assert 0.7 < value.std(ddof=1) / err.mean() < 1.4
        assert abs(value.mean() - truth) < err.mean()


def test_fit_onset_fixed_t_c():
    t = np.linspace(0, 10, 41)
    P = onset_curve(t, 3.7, 2.3, 0.02)
    f = fit_onset(t, P, t_c=3.7)
    assert (f.t_c, f.t_c_err) == (3.7, 0.0)
    assert f.exponent == pytest.approx(2.3, rel=1e-9)
    assert f.n_points == np.count_nonzero(t > 3.7)


def test_fit_onset_window():
    # Beyond t_max the data follow another law; the window excludes them.
    t = np.linspace(0, 10, 41)
    P = np.where(t <= 7, onset_curve(t, 3.7, 2.3, 0.02), 5.0)
    f = fit_onset(t, P, t_max=7.0)
    assert f.exponent == pytest.approx(2.3, rel=1e-6)
    g = fit_onset(t, P, P_max=1.0)  # stops at the first P > 1
    assert g.exponent == pytest.approx(2.3, rel=1e-6)


@pytest.mark.parametrize(
    ("P", "match"),
    [
        (np.zeros(10), "no onset in range: P is 0 at every t"),
        (np.linspace(0.1, 1, 10), r"no onset in range: P > 0 already at the first t \(0\)"),
        (np.r_[np.zeros(8), 0.1, 0.2], "too few points above the onset: need 3"),
    ],
)
def test_fit_onset_ill_posed(P, match):
    with pytest.raises(cp.IllPosedFitError, match=match):
        fit_onset(np.arange(10.0), P)


def test_fit_onset_bad_input():
    with pytest.raises(cp.CondpercError, match=r"P: must have the same length as t \(3\)"):
        fit_onset([1, 2, 3], [0, 1])
    with pytest.raises(cp.CondpercError, match=r"t: element 1 is not finite \(nan\)"):
        fit_onset([1, np.nan, 3], [0, 1, 2])
    with pytest.raises(cp.CondpercError, match="P: must be non-negative"):
        fit_onset([1, 2, 3, 4], [0, -1, 2, 3])
    with pytest.raises(cp.CondpercError, match="sigma: must be positive"):
        fit_onset([1, 2, 3, 4, 5], [0, 1, 2, 3, 4], sigma=[1, 1, 0, 1, 1])
    with pytest.raises(cp.IllPosedFitError, match="t: no points"):
        fit_onset([], [])


def test_fit_beta_on_strength_curve():
    # P∞ = 0.9 (p - 1/2)^(5/36) above p_c = 1/2 (β of 2D percolation).
    p = np.linspace(0.3, 0.8, 51)
    P = 0.9 * np.maximum(p - 0.5, 0) ** (5 / 36)
    f = fit_beta(p, P)
    assert f.quantity == "beta"
    assert f.exponent == pytest.approx(5 / 36, rel=1e-6)
    assert f.p_c == pytest.approx(0.5, abs=1e-9)
    g = fit_beta(p, P, p_c=0.5)
    assert g.exponent == pytest.approx(5 / 36, rel=1e-9) and g.p_c_err == 0.0


def test_fit_gamma_below_and_above():
    # S = 2 |p - 1/2|^(-43/18) (γ of 2D percolation) on both sides.
    p = np.r_[np.linspace(0.2, 0.47, 20), 0.5 - 1e-3, np.linspace(0.53, 0.8, 20)]
    S = 2 * np.abs(p - 0.5) ** (-43 / 18)
    below = fit_gamma(p, S)  # p_c free, points below the peak at 0.499
    assert below.exponent == pytest.approx(43 / 18, rel=1e-6)
    assert below.p_c == pytest.approx(0.5, abs=1e-7)
    assert below.n_points == 20
    above = fit_gamma(p, S, p_c=0.5, side="above")
    assert above.exponent == pytest.approx(43 / 18, rel=1e-9)
    assert above.amplitude == pytest.approx(2.0, rel=1e-9)
    windowed = fit_gamma(p, S, p_c=0.5, window=0.1)
    assert windowed.n_points == np.count_nonzero((p < 0.5) & (p >= 0.4))


def test_fit_gamma_ill_posed_and_bad_input():
    p = np.linspace(0.1, 0.5, 5)
    S = np.r_[1.0, 2.0, 3.0, 10.0, 5.0]  # peak at the 4th point: 3 points below
    with pytest.raises(cp.IllPosedFitError, match="too few points below the peak of S: need 4"):
        fit_gamma(p, S)
    with pytest.raises(cp.CondpercError, match="side: must be 'below' or 'above'"):
        fit_gamma(p, S, side="left")
    with pytest.raises(cp.CondpercError, match="S: must be positive"):
        fit_gamma(p, [0.0, 1, 2, 3, 4], p_c=0.45)


def test_scaling_relations_exact_2d():
    # docs/references.md: α = -2/3, ν = 4/3, δ = 91/5, Δ = 91/36 from β = 5/36, γ = 43/18.
    r = scaling_relations(5 / 36, 43 / 18)
    assert r.gap == pytest.approx(91 / 36, rel=1e-14)
    assert r.alpha == pytest.approx(-2 / 3, rel=1e-14)
    assert r.nu == pytest.approx(4 / 3, rel=1e-14)
    assert r.delta == pytest.approx(91 / 5, rel=1e-14)
    assert r.alpha + 2 * r.beta + r.gamma == pytest.approx(2.0, rel=1e-14)  # Rushbrooke


def test_scaling_relations_paper_values():
    # The paper's β = 2.1, γ = 0.57 give its Δ = 2.7, α = -2.8, ν = 2.4,
    # δ = 1.3 (as printed, rounded); unrounded values by hand from Eq. 14.
    r = scaling_relations(2.1, 0.57)
    assert (r.gap, r.alpha, r.nu, r.delta) == pytest.approx((2.67, -2.77, 2.385, 2.67 / 2.1))
    assert (round(r.gap, 1), round(r.alpha, 1), round(r.nu, 1), round(r.delta, 1)) == (
        2.7,
        -2.8,
        2.4,
        1.3,
    )


def test_scaling_relations_error_propagation():
    # First-order propagation against central finite differences.
    b, g, sb, sg = 0.2, 2.0, 0.01, 0.05
    r = scaling_relations(b, g, beta_err=sb, gamma_err=sg)
    h = 1e-6
    for name in ("gap", "alpha", "nu", "delta"):
        db = (
            getattr(scaling_relations(b + h, g), name) - getattr(scaling_relations(b - h, g), name)
        ) / (2 * h)
        dg = (
            getattr(scaling_relations(b, g + h), name) - getattr(scaling_relations(b, g - h), name)
        ) / (2 * h)
        assert getattr(r, f"{name}_err") == pytest.approx(math.hypot(db * sb, dg * sg), rel=1e-6)
    with pytest.raises(cp.CondpercError, match="beta: must be non-zero"):
        scaling_relations(0.0, 1.0)
    with pytest.raises(cp.CondpercError, match="gamma: must be a finite number"):
        scaling_relations(0.1, float("nan"))
    with pytest.raises(cp.CondpercError, match="d: must be a positive integer"):
        scaling_relations(0.1, 1.0, d=0)


def test_fit_power_law_exact_and_with_correction():
    x = np.array([8.0, 16, 32, 64, 128])
    f = fit_power_law(x, 3 * x**-0.5)
    assert (f.exponent, f.amplitude) == pytest.approx((-0.5, 3.0), rel=1e-12)
    assert f.dof == 3 and f.exponent_err == pytest.approx(0.0, abs=1e-12)
    y = 2 * x**1.8 * (1 + 0.7 / x)
    g = fit_power_law(x, y, sigma=0.01 * y, correction=1.0)
    assert (g.exponent, g.amplitude, g.correction_amplitude) == pytest.approx(
        (1.8, 2.0, 0.7), rel=1e-6
    )
    # Without the correction the same data give a biased exponent.
    assert fit_power_law(x, y).exponent < 1.8 - 0.01
    with pytest.raises(cp.IllPosedFitError, match="too few points for a power law"):
        fit_power_law(x[:2], y[:2])
    with pytest.raises(cp.CondpercError, match="x, y: must be positive"):
        fit_power_law(x, -y)


def _synthetic_crossings(rng, sizes, n, p_c=0.5, nu=4 / 3, width=0.4):
    """Samples of crossing indicators with R_L(p) = Φ((p - p_c) L^(1/ν) / width)."""
    ps, cs = [], []
    for L in sizes:
        p = p_c + np.linspace(-1, 1, 21) * L ** (-1 / nu)
        R = norm.cdf((p - p_c) * L ** (1 / nu) / width)
        # Correlated across p within one sample, as a real history is: one
        # uniform threshold per sample.
        u = rng.random((n, 1))
        cs.append(u < R)
        ps.append(p)
    return ps, cs


def test_fit_collapse_recovers_p_c_and_nu():
    rng = np.random.default_rng(3)
    sizes = [16, 32, 64, 128]
    ps, cs = _synthetic_crossings(rng, sizes, 1000)
    f = fit_collapse(sizes, ps, cs, n_bootstrap=60, rng=4)
    # Known p_c = 1/2 and ν = 4/3 of the generating curves, within 3 sigma.
    assert abs(f.p_c - 0.5) < 3 * f.p_c_err and f.p_c_err < 0.002
    assert abs(f.nu - 4 / 3) < 3 * f.nu_err and f.nu_err < 0.1
    assert f.sizes == (16, 32, 64, 128) and f.n_bootstrap == 60
    # The scaled variable puts p_c at 0.
    assert f.scaled(f.p_c, 64) == 0.0


def test_fit_collapse_shared_grid_etch_time():
    # The same collapse on an etch-time axis with one grid for all sizes:
    # synthetic R_L(t) = Φ((t - 4.2) L^(1/2) / 3), i.e. t_c = 4.2, ν = 2.
    rng = np.random.default_rng(9)
    sizes = [10, 20, 40, 80]
    t = np.linspace(2.0, 6.4, 45)
    cs = [rng.random((800, 1)) < norm.cdf((t - 4.2) * L**0.5 / 3) for L in sizes]
    f = fit_collapse(sizes, t, cs, n_bootstrap=40, rng=1)
    assert abs(f.p_c - 4.2) < 3 * f.p_c_err and abs(f.nu - 2.0) < 3 * f.nu_err
    assert f.nu_err < 0.3


def test_fit_collapse_bad_input():
    rng = np.random.default_rng(0)
    ps, cs = _synthetic_crossings(rng, [16, 32], 50)
    with pytest.raises(cp.IllPosedFitError, match="at least 2 sizes"):
        fit_collapse([16], ps[:1], cs[:1])
    with pytest.raises(cp.CondpercError, match=r"crossings: entry 1 must have shape"):
        fit_collapse([16, 32], ps, [cs[0], cs[1][:, :3]])
    with pytest.raises(cp.CondpercError, match="crossings: entry 0 must hold 0/1"):
        fit_collapse([16, 32], ps, [cs[0] * 2.0, cs[1]])
    with pytest.raises(cp.CondpercError, match="window: must satisfy"):
        fit_collapse([16, 32], ps, cs, window=(0.9, 0.1))
    flat = [np.zeros_like(c) for c in cs]  # nothing ever crosses
    with pytest.raises(cp.IllPosedFitError, match="too few points with crossing probability"):
        fit_collapse([16, 32], ps, flat)
