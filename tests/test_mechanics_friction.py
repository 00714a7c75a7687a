"""Contact friction in the sliding model: a tangential spring on every contact.

References: finite differences of the energy (the kernel's gradient and
Hessian), the geometry of a 2 x 2 bundle of touching cylinders (frictionless:
it shears into two equilateral triangles, 5 contacts, see
test_mechanics_sliding.py; with a contact stiffer than the cantilevers it
keeps its square, 4 contacts, as welded bundles do), and the uninterrupted
etch (a resumed one must equal it bit for bit).
"""

from __future__ import annotations

import numpy as np
import pytest
from _geometry import all_gaps

import condperc as cp
from condperc.mechanics import MechanicsOptions, _run
from condperc.mechanics._model import ArrayModel
from condperc.mechanics._relax import ContactLog
from condperc.mechanics._sliding import _System

PAPER = cp.preset("paper", contact_model="sliding")
SQUARE = PAPER.replace(rows=2, cols=2, boundary="free", length_spread=0.0, t_max=14.0)


def _system_with_contacts(friction: float):
    """A 3 x 3 free array with two contacts at slightly stretched lengths, tips displaced."""
    params = PAPER.replace(rows=3, cols=3, boundary="free", contact_friction=friction)
    rng = np.random.default_rng(4)
    # contacts 100x softer than the default: the stretched contacts' energy
    # (k_c ext^2 / 2, ~1e6 here with 1e10) would leave the 4e-4 of friction
    # energy only 8 significant digits in the difference of two totals
    model = ArrayModel(params, rng.uniform(0.85, 1.0, 9),
                       MechanicsOptions(contact_stiffness=1e8))
    model.set_time(8.0)
    u = 0.05 * rng.standard_normal((9, 2))
    # wires 0 and 1 (a row) and 0 and 3 (a column) pulled to touching distance
    rest = model.two_r + model.d0
    u[1] = u[0] + np.array([rest - model.pitch + 0.01, 0.03])
    u[3] = u[0] + np.array([-0.02, rest - model.pitch - 0.005])
    model.update_list(u, force=True)
    contacts = ContactLog()
    contacts.add(0, 1, 8.0, (0.0, 1.0))
    contacts.add(0, 3, 8.0, (-1.0, 0.0))
    system = _System(model, contacts, np.arange(9), False, {})
    return model, u, system


@pytest.mark.parametrize("friction", [0.0, 3e-4])
def test_energy_gradient_and_hessian_agree_with_finite_differences(friction):
    model, u, system = _system_with_contacts(friction)
    assert (model.k_f > 0) == (friction > 0)
    _, grad, h_s, h_p, _ = system.evaluate(model, u)
    rng = np.random.default_rng(5)
    v = rng.standard_normal(u.shape)
    h = 1e-6
    e_plus = system.evaluate(model, u + h * v, want_hessian=False)[0]
    e_minus = system.evaluate(model, u - h * v, want_hessian=False)[0]
    assert (e_plus - e_minus) / (2 * h) == pytest.approx(float(np.sum(grad * v)), rel=1e-6)
    # Hessian-vector product from the 2x2 blocks against differences of the gradient
    g_plus = system.evaluate(model, u + h * v, want_hessian=False)[1]
    g_minus = system.evaluate(model, u - h * v, want_hessian=False)[1]
    hv = h_s[:, 0:1] * v * [1, 0] + h_s[:, 1:2] * v[:, ::-1] + h_s[:, 2:3] * v * [0, 1]
    for k, (i, j) in enumerate(zip(system.pi, system.pj, strict=True)):
        block = np.array([[h_p[k, 0], h_p[k, 1]], [h_p[k, 1], h_p[k, 2]]])
        rel = block @ (v[i] - v[j])
        hv[i] += rel
        hv[j] -= rel
    np.testing.assert_allclose(hv, (g_plus - g_minus) / (2 * h), rtol=1e-5,
                               atol=1e-6 * np.abs(hv).max())


def test_friction_spring_adds_exactly_its_energy():
    # at the tangents above, the friction energy is k_f (s . t)^2 / 2 per contact
    m0, u, s0 = _system_with_contacts(0.0)
    m1, _, s1 = _system_with_contacts(3e-4)
    sep = (m1.sites[[0, 0]] - m1.sites[[1, 3]]) + (u[[0, 0]] - u[[1, 3]])
    along = np.array([sep[0] @ [0.0, 1.0], sep[1] @ [-1.0, 0.0]])
    expected = 0.5 * m1.k_f * float(np.sum(along ** 2))
    assert s1.evaluate(m1, u)[0] - s0.evaluate(m0, u)[0] == pytest.approx(expected, rel=1e-9)


def test_stiff_contacts_keep_the_square_bundle_square():
    # k_ref at t = 14 is 8.6e-5 N/m; a contact 100 times stiffer than that
    # holds the square's contact directions (4 contacts, no diagonal), where a
    # frictionless bundle shears into two equilateral triangles (5 contacts)
    stiff = SQUARE.replace(contact_friction=1e-2)
    run = cp.simulate_etch(stiff, rng=0, times=[10.0, 14.0])
    assert len(run.contacts) == 4
    x = run.tip_positions(14.0)
    for a, b, c in ((0, 1, 2), (1, 0, 3), (2, 0, 3), (3, 1, 2)):  # corner, its two sides
        v1, v2 = x[b] - x[a], x[c] - x[a]
        angle = np.degrees(np.arccos(v1 @ v2 / np.linalg.norm(v1) / np.linalg.norm(v2)))
        assert angle == pytest.approx(90.0, abs=1.0)
    gaps = all_gaps(run, 14.0)
    e = run.edges(14.0)
    np.testing.assert_allclose(gaps[e[:, 0], e[:, 1]], SQUARE.contact_distance, atol=1e-12)
    assert len(cp.simulate_etch(SQUARE, rng=0, times=[14.0]).contacts) == 5


def test_resumed_etch_with_friction_equals_the_uninterrupted_one(tmp_path, monkeypatch):
    params = PAPER.replace(rows=8, cols=8, t_max=9.0, contact_friction=1e-4)
    whole = cp.simulate_etch(params, rng=3)
    assert len(whole.contacts) > 0
    path = tmp_path / "etch.npz"
    original = _run._advance
    calls = {"n": 0}

    def advance(*args, **kwargs):
        if calls["n"] == 150:  # mid-etch, after the first contacts
            raise KeyboardInterrupt
        calls["n"] += 1
        return original(*args, **kwargs)

    monkeypatch.setattr(_run, "_advance", advance)
    with pytest.raises(KeyboardInterrupt):
        cp.simulate_etch(params, rng=3, checkpoint=path, checkpoint_interval=0.0)
    monkeypatch.setattr(_run, "_advance", original)
    with np.load(path) as z:
        assert np.isfinite(z["contact_tangent"]).all() and z["contact_tangent"].shape[0] > 0
    resumed = cp.simulate_etch(params, rng=3, checkpoint=path)
    np.testing.assert_array_equal(resumed.displacements, whole.displacements)
    np.testing.assert_array_equal(resumed.contacts.t_on, whole.contacts.t_on)
