"""The closed-form physics against docs/references.md."""

import math

import numpy as np
import pytest

from condperc import physics

# The paper's constants as printed (Silverberg 2008, Sec. 2).
R, G0, L, A_PAPER, E_PAPER = 20e-9, 10e-9, 500e-9, 1e-20, 7.8e7


def test_tip_force_paper_example():
    # F = A L sqrt(R) / (16 D^2.5) (paper Eq. 6): 1e-20 * 5e-7 * sqrt(2e-8) / (16 * 1e-8**2.5)
    # = 4.419e-12 N.  The paper prints 44 pN, which is what A = 1e-19 J gives.
    f = physics.tip_force(G0, L, R, A_PAPER)
    assert f == pytest.approx(4.4194e-12, rel=1e-4)
    assert physics.tip_force(G0, L, R, 1e-19) == pytest.approx(44.19e-12, rel=1e-4)


def test_equal_radii_reduce_general_formulas():
    # With R1 = R2 = R, sqrt(R1 R2 / (R1 + R2)) = sqrt(R / 2) (Israelachvili).
    gaps = np.array([0.5e-9, 2e-9, 10e-9])
    f_gen = physics.cylinder_force(gaps, L, R, R, A_PAPER)
    np.testing.assert_allclose(physics.tip_force(gaps, L, R, A_PAPER), f_gen, rtol=1e-14)
    w = physics.tip_energy(gaps, L, R, A_PAPER)
    np.testing.assert_allclose(w, -A_PAPER * L * math.sqrt(R / 2) / (12 * math.sqrt(2) * gaps**1.5),
                               rtol=1e-14)


def test_force_is_minus_energy_derivative():
    # F = -dW/dD, checked by central differences on unequal radii.
    d, h = 3e-9, 1e-13
    w = lambda x: physics.cylinder_energy(x, L, 20e-9, 35e-9, A_PAPER)  # noqa: E731
    numeric = -(w(d + h) - w(d - h)) / (2 * h)
    assert -numeric == pytest.approx(physics.cylinder_force(d, L, 20e-9, 35e-9, A_PAPER),
                                     rel=1e-6)


def test_cantilever_deflection_paper_example():
    # F L^3 / (3 E I) with F = 4.42 pN and the paper's E = 7.8e7 Pa: 18.8 nm
    # (the paper prints 19 nm; docs/model.md, "The paper audit").
    f = physics.tip_force(G0, L, R, A_PAPER)
    assert physics.cantilever_deflection(f, L, R, E_PAPER) == pytest.approx(18.79e-9, rel=1e-3)
    # I = pi R^4 / 4, k = 3 E I / L^3
    assert physics.second_moment(R) == pytest.approx(math.pi * R**4 / 4, rel=1e-15)
    assert physics.cantilever_stiffness(L, R, E_PAPER) == pytest.approx(
        3 * E_PAPER * math.pi * R**4 / 4 / L**3, rel=1e-15)


@pytest.mark.parametrize(
    "youngs_modulus, hamaker, expected",
    [
        (7.8e7, 1e-20, 213e-9),    # paper's constants as printed (docs/model.md)
        (78e9, 1e-20, 1196e-9),    # corrected modulus (docs/model.md)
        (78e9, 2.5e-19, 535e-9),   # corrected modulus and Au-water-Au Hamaker (docs/model.md)
    ],
)
def test_pair_snap_in_length(youngs_modulus, hamaker, expected):
    got = physics.pair_snap_in_length(R, G0, youngs_modulus, hamaker)
    assert got == pytest.approx(expected, rel=2e-3)


def test_pair_snap_in_is_a_tangency():
    # At L*, each tip has moved x = g0/7 and the force balance k x = C L / g^2.5
    # is tangent: k = 5 C L / g^3.5 with g = 5 g0 / 7 (docs/references.md derivation).
    ls = physics.pair_snap_in_length(R, G0, E_PAPER, A_PAPER)
    k = physics.cantilever_stiffness(ls, R, E_PAPER)
    c = physics.force_constant(R, A_PAPER)
    g = 5 * G0 / 7
    assert k * (G0 / 7) == pytest.approx(c * ls / g**2.5, rel=1e-12)
    assert k == pytest.approx(5 * c * ls / g**3.5, rel=1e-12)


def test_lattice_instability_ratio():
    # L_lat / L* = (7/5)^(7/8) / 2^(1/4) = 1.1288 (docs/model.md: 1.13).
    ratio = (physics.lattice_instability_length(R, G0, E_PAPER, A_PAPER)
             / physics.pair_snap_in_length(R, G0, E_PAPER, A_PAPER))
    assert ratio == pytest.approx((7 / 5) ** (7 / 8) / 2 ** 0.25, rel=1e-12)
    assert ratio == pytest.approx(1.13, abs=0.005)


def test_dimensionless_group_at_snap_in():
    # lambda(L*) = C L*^4 / (E I g0^3.5) = 3 (5/7)^3.5 / 5 by the snap-in formula.
    ls = physics.pair_snap_in_length(R, G0, E_PAPER, A_PAPER)
    lam = physics.dimensionless_group(ls, R, G0, E_PAPER, A_PAPER)
    assert lam == pytest.approx(3 * (5 / 7) ** 3.5 / 5, rel=1e-12)


def test_elastica_small_load_is_euler_bernoulli():
    # delta / L -> alpha / 3 as alpha -> 0 (F L^3 / (3 E I)).
    alpha = np.array([1e-4, 1e-3, 1e-2])
    np.testing.assert_allclose(physics.elastica_deflection(alpha), alpha / 3, rtol=2e-4)


@pytest.mark.parametrize(
    "alpha, delta",
    # Bisshopp & Drucker (1945), table of vertical tip deflection for a
    # cantilever with a perpendicular end load: alpha = 1 -> 0.3017, alpha = 10 -> 0.8106.
    [(1.0, 0.3017), (10.0, 0.8106)],
)
def test_elastica_against_bisshopp_drucker(alpha, delta):
    assert physics.elastica_deflection(alpha) == pytest.approx(delta, abs=2e-4)


def test_elastica_inverse_round_trip():
    alpha = np.array([0.01, 0.5, 2.0, 7.0])
    back = physics.elastica_load(physics.elastica_deflection(alpha))
    np.testing.assert_allclose(back, alpha, rtol=5e-5)


def test_elastica_refuses_out_of_table():
    with pytest.raises(ValueError, match="elastica load"):
        physics.elastica_deflection(-1.0)
