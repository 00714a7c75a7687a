"""Simmons tunnelling across open sub-nanometre gaps (Params.tunnelling, off by default)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.constants import e, h, m_e
from scipy.integrate import quad

import condperc as cp
from condperc import conduction
from condperc.circuit import build_network, conductance_history, solve, tunnel_pairs

EV = 1.602176634e-19


def simmons_current_density(gap, barrier, volts):
    """Simmons' intermediate-voltage formula for a rectangular barrier (beta = 1).

    J = e / (2 pi h s^2) [phi exp(-A sqrt(phi)) - (phi + eV) exp(-A sqrt(phi + eV))],
    A = 4 pi s sqrt(2 m) / h (J. G. Simmons, J. Appl. Phys. 34, 1793, 1963, Eq. 20
    with phi in joules).
    """
    a = 4 * math.pi * gap * math.sqrt(2 * m_e) / h
    ev = e * volts
    return e / (2 * math.pi * h * gap**2) * (barrier * math.exp(-a * math.sqrt(barrier))
                                             - (barrier + ev) * math.exp(-a * math.sqrt(barrier + ev)))


@pytest.mark.parametrize("gap", [0.5e-9, 1e-9, 2e-9])
def test_low_bias_limit_of_the_simmons_formula(gap):
    # J / V at V -> 0 of Eq. 20 is Eq. 25's conductance times (1 - 2 / (A sqrt(phi))):
    # Eq. 25 keeps the leading term in A sqrt(phi) (exact derivative of Eq. 20)
    phi = 1.0 * EV
    a_root = 4 * math.pi * gap * math.sqrt(2 * m_e * phi) / h
    volts = 1e-7
    per_volt = simmons_current_density(gap, phi, volts) / volts
    g_area = conduction.simmons_conductance(gap, 1.0, phi)
    assert per_volt == pytest.approx(g_area * (1 - 2 / a_root), rel=1e-5)


def test_pair_conductance_is_the_integral_over_the_faces():
    # sphere R on a flat: G = int 2 pi r G_area(s + r^2 / 2R) dr (quadrature) = 2 pi R C E1
    radius, phi, gap = 20e-9, 1.0 * EV, 0.4e-9

    def integrand(r):
        return 2 * math.pi * r * conduction.simmons_conductance(gap + r * r / (2 * radius),
                                                                1.0, phi)

    ref, _ = quad(integrand, 0, 40e-9, epsabs=0, epsrel=1e-12, limit=400)
    assert conduction.simmons_pair_conductance(gap, radius, phi) == pytest.approx(ref,
                                                                                rel=1e-9)
    # an order of magnitude per ~0.1 nm (kappa = 5.1 / nm at 1 eV): 0.4 nm -> 0.5 nm
    ratio = (conduction.simmons_pair_conductance(0.5e-9, radius, phi)
             / conduction.simmons_pair_conductance(0.4e-9, radius, phi))
    assert 0.2 < ratio < 0.45


@dataclasses.dataclass(frozen=True)
class Tips(cp.ContactHistory):
    """A contact history with tip positions at snapshot times, as an EtchRun has."""

    tips: np.ndarray = None
    params: cp.Params | None = None

    def tip_positions(self, t):
        return self.tips

    def exposed_lengths(self, t):
        return np.full(self.n_wires, 100e-9 * t)


def test_two_tips_half_a_nanometre_apart():
    # 1 x 2 array, no contact, tips 0.5 nm apart: G = 1 / (2 (R_e + R_w) + 1 / G_t)
    p = cp.preset("paper", rows=1, cols=2, tunnelling=True, barrier_height="1 eV")
    gap = 0.5e-9
    tips = np.array([[0.0, 0.0], [2 * p.radius + gap, 0.0]])
    hist = Tips(1, 2, cp.Contacts([], [], []), times=np.array([0.0, 10.0]), tips=tips, params=p)
    g_t = conduction.simmons_pair_conductance(gap, p.radius, p.barrier_height)
    found = tunnel_pairs(hist, 10.0, p)
    pairs, g = found.pairs, found.conductance
    assert pairs.tolist() == [[0, 1]] and g == pytest.approx([g_t], rel=1e-14)
    # the result was a (pairs, conductance) tuple: unpacking it works and warns
    with pytest.warns(DeprecationWarning, match=r"unpacking tunnel_pairs\(\)"):
        old_pairs, old_g = found
    assert old_pairs is found.pairs and old_g is found.conductance
    r_w = cp.circuit.wire_resistivity(p) * 1e-6 / (math.pi * p.radius**2)
    expected = 1 / (2 * (p.electrode_resistance + r_w) + 1 / g_t)
    assert solve(build_network(hist, 10.0, p)).conductance == pytest.approx(expected,
                                                                           rel=1e-12)
    assert conductance_history(hist, times=[10.0], params=p).conductance[0] == pytest.approx(expected, rel=1e-12)
    # off by default, and nothing beyond the cut-off
    assert conductance_history(hist, times=[10.0],
                               params=p.replace(tunnelling=False)).conductance[0] == 0.0
    assert tunnel_pairs(hist, 10.0, p.replace(tunnelling_cutoff="0.4 nm")).pairs.size == 0
    assert cp.preset("paper").tunnelling is False


def test_no_tunnelling_across_a_contact():
    p = cp.preset("paper", rows=1, cols=2, tunnelling=True)
    tips = np.array([[0.0, 0.0], [2 * p.radius + p.contact_distance, 0.0]])
    hist = Tips(1, 2, cp.Contacts([0], [1], [5.0]), times=np.array([0.0, 10.0]), tips=tips,
                params=p)
    assert tunnel_pairs(hist, 10.0, p).pairs.size == 0
    expected_contact = 1 / (2 * p.electrode_resistance + p.contact_resistance
                            + 2 * cp.circuit.wire_resistivity(p) * 1e-6
                            / (math.pi * p.radius**2))
    assert solve(build_network(hist, 10.0, p)).conductance == pytest.approx(expected_contact,
                                                                           rel=1e-12)
