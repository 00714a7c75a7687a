"""Junction and wire physics (condperc.conduction) and the physical junction model."""

from __future__ import annotations

import math

import numpy as np
import pytest
import tomli_w
from scipy.constants import e, h, hbar

import condperc as cp
from condperc import conduction
from condperc.circuit import (
    build_network,
    contact_resistance_quantiles,
    contact_resistances,
    solve,
    wire_resistivity,
)
from condperc.circuit._bonds import lattice_bonds
from condperc.cli.main import main


def _md_radius(lam_target):
    """Inputs giving Maugis' lambda = lam_target; returns (radius, E, nu, W, D0, (pi W R^2/K)^1/3)."""
    radius, nu, work, d0 = 20e-9, 0.0, 0.1, 0.2e-9
    # lambda = 2 sigma0 (R / (pi W K^2))^(1/3), sigma0 = W / (0.97 D0); solve for K
    sigma0 = work / (0.97 * d0)
    k = math.sqrt(radius / (math.pi * work) * (2.0 * sigma0 / lam_target) ** 3)
    youngs = 3.0 * k / 4.0 * 2.0 * (1.0 - nu**2)
    scale = (math.pi * work * radius**2 / k) ** (1.0 / 3.0)
    return radius, youngs, nu, work, d0, scale


@pytest.mark.parametrize(("lam", "factor", "rel"), [
    # DMT at zero load: a^3 = 2 pi W R^2 / K (Derjaguin, Muller & Toporov 1975;
    # Maugis 1992 lambda -> 0); the first correction is O(lambda)
    (1e-5, 2.0 ** (1 / 3), 1e-4),
    # JKR at zero load: a^3 = 6 pi W R^2 / K (Johnson, Kendall & Roberts 1971;
    # Maugis 1992 lambda -> inf)
    (1e4, 6.0 ** (1 / 3), 1e-6),
])
def test_maugis_dugdale_tends_to_dmt_and_jkr(lam, factor, rel):
    radius, youngs, nu, work, d0, scale = _md_radius(lam)
    a = conduction.maugis_zero_load_radius(radius, youngs, nu, work, d0)
    assert a / scale == pytest.approx(factor, rel=rel)


def test_maugis_dugdale_radius_grows_from_dmt_to_jkr():
    # the zero-load radius rises monotonically between the two limits (Maugis 1992, Fig. 4)
    radii = [conduction.maugis_zero_load_radius(*_md_radius(lam)[:5]) / _md_radius(lam)[5]
             for lam in (0.01, 0.1, 0.5, 1.0, 2.0, 5.0, 50.0)]
    assert np.all(np.diff(radii) > 0)
    assert 2 ** (1 / 3) < radii[0] and radii[-1] < 6 ** (1 / 3)


def test_work_of_adhesion_and_tabor_parameter():
    # W = A / (12 pi D0^2) (Israelachvili): A = 2.5e-19 J, D0 = 0.165 nm -> 0.2436 J/m^2
    w = conduction.work_of_adhesion(2.5e-19, 0.165e-9)
    assert w == pytest.approx(2.5e-19 / (12 * math.pi * 0.165e-9**2), rel=1e-15)
    assert w == pytest.approx(0.2436, rel=1e-3)
    # gold (E = 78 GPa, nu = 0.44, R = 20 nm): mu = (R W^2 / (E*^2 D0^3))^(1/3) = 0.483,
    # between DMT (< 0.1) and JKR (> 5): the Maugis-Dugdale regime
    c = conduction.adhesive_contact(cp.preset("gold"))
    e_star = 78e9 / (2 * (1 - 0.44**2))
    assert c.tabor == pytest.approx((20e-9 * w**2 / (e_star**2 * 0.165e-9**3)) ** (1 / 3),
                                    rel=1e-12)
    assert c.regime == "Maugis-Dugdale" and 0.4 < c.tabor < 0.6
    # the paper's printed E = 7.8e7 Pa (and A = 1e-20 J) makes the wires soft: JKR
    assert conduction.adhesive_contact(cp.preset("paper")).regime == "JKR"


def test_wexler_recovers_sharvin_and_maxwell():
    rho, mfp = 2.2e-8, 37.7e-9
    # a << l: ballistic, R -> Sharvin 4 rho l / (3 pi a^2); the Maxwell term is O(a / l)
    a = 1e-4 * mfp
    assert conduction.wexler_resistance(a, rho, mfp) / conduction.sharvin_resistance(
        a, rho, mfp) == pytest.approx(1.0, rel=1e-4)
    # a >> l: diffusive, R -> Maxwell rho / (2 a) (Gamma(0) = 1); the Sharvin term is O(l / a)
    a = 1e4 * mfp
    assert conduction.wexler_resistance(a, rho, mfp) / conduction.maxwell_resistance(
        a, rho) == pytest.approx(1.0, rel=1e-4)
    # Nikolic & Allen's Gamma: 1 at K = 0, 0.83 / 1.33 at K -> inf
    assert conduction.wexler_gamma(0.0) == 1.0
    assert conduction.wexler_gamma(1e12) == pytest.approx(0.83 / 1.33, rel=1e-9)


def test_sharvin_resistance_is_the_free_electron_point_contact():
    # free electrons: rho l = 3 pi^2 hbar / (k_F^2 e^2), so 4 rho l / (3 pi a^2) is
    # Sharvin's G = (2 e^2 / h) (k_F a / 2)^2 (Sharvin, JETP 21, 655, 1965)
    k_f, a = 1.21e10, 2e-9
    rho_l = 3 * math.pi**2 * hbar / (k_f**2 * e**2)
    g_sharvin = 2 * e**2 / h * (k_f * a / 2) ** 2
    assert conduction.sharvin_resistance(a, rho_l, 1.0) == pytest.approx(1 / g_sharvin,
                                                                         rel=1e-12)


@pytest.mark.parametrize(("alpha", "expected", "rel"), [
    # Mayadas & Shatzkes 1970: rho/rho0 -> 1 + 3 alpha / 2 (small alpha) and
    # 4 alpha / 3 (large alpha)
    (1e-4, 1 + 1.5e-4, 1e-7),
    (1e4, 4e4 / 3, 1e-4),
])
def test_mayadas_shatzkes_limits(alpha, expected, rel):
    # alpha = (l / D) R / (1 - R); R = 0.5 makes alpha = l / D
    ratio = conduction.mayadas_shatzkes_resistivity(1.0, alpha * 40e-9, 40e-9, 0.5)
    assert ratio == pytest.approx(expected, rel=rel)


def test_mayadas_shatzkes_is_continuous_where_the_series_takes_over():
    below = conduction.mayadas_shatzkes_resistivity(1.0, 999.999e-9, 1e-9, 0.5)
    above = conduction.mayadas_shatzkes_resistivity(1.0, 1000.001e-9, 1e-9, 0.5)
    assert above == pytest.approx(below, rel=1e-5)


def test_wire_resistivity_of_the_presets():
    # Au: l = 37.7 nm, grains = wire diameter 40 nm, R = 0.4: alpha = 0.628 and
    # rho = 1.88 rho_bulk (Mayadas & Shatzkes Eq. 9 evaluated by hand: 3 (1/3 - 0.314
    # + 0.3948 - 0.2481 ln 2.592) = 0.5332)
    p = cp.preset("paper")
    assert wire_resistivity(p) == pytest.approx(2.2e-8 / 0.5333, rel=2e-3)
    assert wire_resistivity(p.replace(size_effect="none")) == 2.2e-8
    assert wire_resistivity(p.replace(grain_size="1 mm")) == pytest.approx(2.2e-8, rel=1e-4)


def _full_lattice(rows, cols):
    b = lattice_bonds(rows, cols)
    return cp.ContactHistory(rows, cols, cp.Contacts(b[:, 0], b[:, 1], np.zeros(len(b))))


@pytest.mark.parametrize("name", ["paper", "gold"])
def test_physical_junctions_in_a_full_lattice(name):
    # every bond a physical junction R_c, edge links R_e + rho_MS v0 t / (pi R^2):
    # G = rows / ((cols - 1) R_c + 2 (R_e + R_w)) (Kirchhoff: no current in the
    # vertical bonds, docs/references.md)
    rows, cols, t = 4, 6, 10.0
    p = cp.preset(name, rows=rows, cols=cols, junction="physical")
    hist = _full_lattice(rows, cols)
    r_c = conduction.adhesive_contact(p).resistance
    np.testing.assert_array_equal(contact_resistances(hist, p, rng=1), r_c)
    r_w = wire_resistivity(p) * p.v0 * t / (math.pi * p.radius**2)
    expected = rows / ((cols - 1) * r_c + 2 * (p.electrode_resistance + r_w))
    assert solve(build_network(hist, t, p)).conductance == pytest.approx(expected, rel=1e-12)
    # the user's contact_resistance plays no part
    g2 = solve(build_network(hist, t, p.replace(contact_resistance=1e6))).conductance
    assert g2 == pytest.approx(expected, rel=1e-12)


def test_gold_junction_figures():
    # gold: a = 2.58 nm from Maugis-Dugdale at mu = 0.48, l/a = 14.6: nearly
    # ballistic, R = 52.8 ohm (Sharvin) + Gamma 4.26 ohm (Maxwell) = 55.5 ohm
    c = conduction.adhesive_contact(cp.preset("gold"))
    assert c.contact_radius == pytest.approx(2.58e-9, rel=5e-3)
    assert c.resistance == pytest.approx(c.sharvin + conduction.wexler_gamma(c.knudsen)
                                         * c.maxwell, rel=1e-14)
    assert 50 < c.resistance < 60
    assert "Maugis-Dugdale" in str(c)


def test_contact_resistance_quantiles():
    p = cp.preset("paper")
    np.testing.assert_array_equal(contact_resistance_quantiles(p), [100.0] * 3)
    ln = contact_resistance_quantiles(p.replace(contact_resistance_model="lognormal"))
    # median 100 ohm, 5 % and 95 %: 100 exp(-+1.6449 * 0.5)
    np.testing.assert_allclose(ln, 100 * np.exp(0.5 * np.array([-1.6448536, 0, 1.6448536])),
                               rtol=1e-7)
    two = contact_resistance_quantiles(p.replace(contact_resistance_model="two_population"))
    np.testing.assert_array_equal(two, [100.0, 100.0, 1e5])  # 10 % poor junctions
    phys = contact_resistance_quantiles(p.replace(junction="physical"))
    assert np.all(phys == conduction.adhesive_contact(p).resistance)


def test_old_params_files_keep_bulk_specified_junctions(tmp_path):
    # a complete file written before these fields existed means bulk wires and
    # specified junctions
    d = cp.preset("paper").to_dict()
    for key in ("junction", "poisson_ratio", "electron_mean_free_path", "size_effect",
                "grain_size", "grain_boundary_reflection"):
        d.pop(key)
    path = tmp_path / "old.toml"
    path.write_text(tomli_w.dumps(d))
    p = cp.load_params(path)
    assert p.junction == "specified" and p.size_effect == "none"
    assert wire_resistivity(p) == p.wire_resistivity


def test_cli_params_reports_the_junction(capsys):
    assert main(["params", "--preset", "gold", "--set", "junction=physical"]) == 0
    out = capsys.readouterr().out
    assert "Maugis-Dugdale" in out and "contact resistance" in out
    assert main(["params", "--set", "junction=welded"]) == 2
    err = capsys.readouterr().err
    assert "junction" in err and err.count("\n") == 1


@pytest.mark.ngspice
def test_transient_deck_follows_the_growing_wire_resistance():
    # behavioural edge links (resistance electrode_resistance + slope * t) against
    # the Kirchhoff G(t) of build_network at each time; electrode_resistance 0
    # leaves only the wire, 0 at t = 0
    from condperc.circuit import conductance_history, ngspice_transient
    from condperc.circuit._bonds import uniform_bond_history

    hist = uniform_bond_history(5, 5, rng=3, t_scale=13.0)
    times = np.arange(1.0, 14.0)
    for r_el in (10.0, 0.0):
        p = cp.preset("paper", rows=5, cols=5, electrode_resistance=r_el)
        g = conductance_history(hist, times=times, params=p).conductance
        current = ngspice_transient(hist, params=p, times=times, ngspice_mode="batch").current
        assert g[-1] > 0
        assert current == pytest.approx(p.bias_voltage * g, rel=1e-6, abs=1e-12)
