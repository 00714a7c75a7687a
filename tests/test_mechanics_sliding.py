"""Tests of the sliding contact model (every wire its own cantilever).

Reference values: the analytic pair snap-in length L* and the lattice
instability length L_lat (condperc.physics), the
lambda = C L^4 / (E I g0^3.5) invariance, the geometry of touching equal
cylinders (a 2 x 2 bundle closes into two equilateral triangles), and
brute-force gaps (scipy.spatial.distance) as the check of every snapshot.
"""

from __future__ import annotations

import numpy as np
import pytest
from _geometry import all_gaps

import condperc as cp
from condperc import physics

# one xdist worker runs this module (pytest --dist loadgroup), so its
# module-scoped results are computed once
pytestmark = pytest.mark.xdist_group("mechanics-sliding")

PAPER = cp.preset("paper", contact_model="sliding")
#: Contacts of these small arrays sit at D0 to the rounding of the positions
#: (metres); the model's promise is 1e-3 nm.
GAP_TOL = 1e-12


@pytest.mark.parametrize("material", [
    dict(),                                             # paper, as printed: L* = 213 nm
    dict(youngs_modulus=78e9, hamaker=1e-20),           # L* = 1196 nm
    dict(youngs_modulus=78e9, hamaker=2.5e-19),         # gold: L* = 535 nm
    dict(youngs_modulus=200e9, hamaker=1.5e-19, radius=30e-9, wall_gap=8e-9),  # Ni
])
def test_pair_snaps_at_analytic_length(material):
    base = PAPER.replace(**material)
    params = base.replace(rows=1, cols=2, boundary="free", length_spread=0.0,
                          v0=base.pair_snap_in_length, t_max=1.05, dt=0.001)
    run = cp.simulate_etch(params, rng=0, times=[1.05])
    assert len(run.contacts) == 1
    # L*^4 = 3 E I g_s^3.5 / (5 C), g_s = 5 g0 / 7 (condperc.physics); v0 = L*, so
    # the snap is at t = 1, caught at the next etch step (0.001)
    assert 1.0 - 1e-12 <= run.contacts.t_on[0] <= 1.0 + 1.5e-3
    assert all_gaps(run, 1.05)[0, 1] == pytest.approx(params.contact_distance, abs=GAP_TOL)


def test_uniform_periodic_lattice_first_contacts_just_after_instability():
    params = PAPER.replace(rows=6, cols=6, boundary="periodic", length_spread=0.0,
                           v0=PAPER.lattice_instability_length, t_max=1.1, dt=0.005)
    run = cp.simulate_etch(params, rng=5, times=[1.1])
    # L_lat^4 = 3 E I g0^3.5 / (10 C) = (1.13 L*)^4 at t = 1 (v0 = L_lat); the
    # exactly symmetric lattice needs the kick off its saddle to leave it
    first = run.contacts.t_on[0]
    assert 1.0 - 1e-9 <= first <= 1.0 + 0.02
    # (7/5)^(7/8) / 2^(1/4) = 1.1288 from the two formulas
    assert PAPER.lattice_instability_length / PAPER.pair_snap_in_length == pytest.approx(
        1.4**0.875 / 2**0.25, rel=1e-12)


def test_two_by_two_bundle_shears_into_a_rhombus_of_two_equilateral_triangles():
    # four free wires of equal length snap into a square at t = 4.3; the square
    # of touching cylinders holds while the cantilevers resist its shear, and
    # at t = 9.3 it shears (the tips slide) until one diagonal touches too: 5
    # contacts, two equilateral triangles
    params = PAPER.replace(rows=2, cols=2, boundary="free", length_spread=0.0, t_max=14.0)
    for seed in range(3):
        run = cp.simulate_etch(params, rng=seed, times=[9.0, 10.0, 12.0, 14.0])
        assert run.contacts.count_at(9.0) == 4
        assert len(run.contacts) == 5
        for t in run.times[1:]:
            gaps = all_gaps(run, t)
            e = run.edges(t)
            assert len(e) == 5
            np.testing.assert_allclose(gaps[e[:, 0], e[:, 1]], params.contact_distance,
                                       atol=GAP_TOL)
            x = run.tip_positions(t)
            for a, b, c in _triangles(e):
                for p, q, r in ((a, b, c), (b, c, a), (c, a, b)):
                    v1, v2 = x[q] - x[p], x[r] - x[p]
                    cos = v1 @ v2 / np.linalg.norm(v1) / np.linalg.norm(v2)
                    assert np.degrees(np.arccos(cos)) == pytest.approx(60.0, abs=0.1)
        # and the triangles stay rigid: from t = 10 to 14 nothing changes
        assert run.contacts.count_at(10.0) == 5


def _triangles(edges):
    es = {tuple(sorted(e)) for e in edges.tolist()}
    nodes = sorted({n for e in es for n in e})
    out = []
    for a in nodes:
        for b in nodes:
            for c in nodes:
                if a < b < c and {(a, b), (b, c), (a, c)} <= es:
                    out.append((a, b, c))
    assert len(out) == 2
    return out


def test_welded_square_stays_square():
    # the comparison model: rigid bundles keep their square packing (no shear)
    params = PAPER.replace(rows=2, cols=2, boundary="free", length_spread=0.0, t_max=14.0,
                           contact_model="welded")
    run = cp.simulate_etch(params, rng=0, times=[14.0])
    assert len(run.contacts) == 4  # the four sides (zipping), no diagonal


def test_stiffer_wires_clump_later_by_lambda_scaling():
    # lambda = C L^4 / (E I g0^3.5): E x 16 is undone by L x 2, i.e. t x 2
    base = PAPER.replace(rows=6, cols=6, boundary="free", t_max=10.0, dt=0.1)
    stiff = base.replace(youngs_modulus=16 * base.youngs_modulus, t_max=20.0, dt=0.2)
    a = cp.simulate_etch(base, rng=2, times=np.arange(1.0, 11.0))
    b = cp.simulate_etch(stiff, rng=2, times=2 * np.arange(1.0, 11.0))
    assert len(a.contacts) > 5
    np.testing.assert_array_equal(a.contacts.i, b.contacts.i)
    np.testing.assert_array_equal(a.contacts.j, b.contacts.j)
    np.testing.assert_allclose(b.contacts.t_on, 2 * a.contacts.t_on, rtol=1e-12)
    np.testing.assert_allclose(b.displacements, a.displacements, atol=1e-15)


@pytest.fixture(scope="module", params=["rigid", "free", "periodic", "lattice"])
def sliding_run(request):
    boundary = "rigid" if request.param == "lattice" else request.param
    neighbours = "lattice" if request.param == "lattice" else "geometric"
    params = PAPER.replace(rows=10, cols=10, boundary=boundary, neighbours=neighbours,
                           t_max=16.0)
    return cp.simulate_etch(params, rng=11)


def test_snapshot_invariants(sliding_run):
    run = sliding_run
    p = run.params
    assert len(run.contacts) > 10
    for k, t in enumerate(run.times):
        assert run.converged[k]
        lmax = p.v0 * t * run.length_factors.max()
        unit = physics.cantilever_stiffness(lmax, p.radius, p.youngs_modulus) * p.wall_gap
        # the residual is the force left on a tip with the least-squares contact
        # forces (the constrained equilibrium): at the tolerance, or at the
        # rounding floor where a Newton step moves no tip by 1e-9 g0 (measured:
        # 1e-16 to 6e-10 k_ref g0 on these arrays, tolerance 1e-9)
        assert run.residual[k] <= p.relax_tolerance * unit
        gaps = all_gaps(run, t)
        # the model's bound: no gap below D0 by more than 1e-3 nm, every contact
        # at D0 within 1e-3 nm (1e-4 g0: contacts close at D0 + contact_eps, and
        # an over-constrained close-packed cluster keeps that mismatch;
        # docs/mechanics.md, "Guarantees")
        assert gaps.min() >= p.contact_distance - 1e-12
        e = run.edges(t)
        if len(e):
            assert np.abs(gaps[e[:, 0], e[:, 1]] - p.contact_distance).max() <= 1e-12
        if run.boundary == "rigid":
            r, c = np.divmod(np.arange(run.n_wires), run.cols)
            ring = (r == 0) | (c == 0) | (r == run.rows - 1) | (c == run.cols - 1)
            assert np.all(run.displacements[k][ring] == 0.0)


@pytest.mark.slow
def test_sliding_clusters_merge_where_welded_bundles_do_not():
    # the physics the model is for: at t = 14 (paper preset, 10 x 10, free) the
    # welded bundles stay small squares, the sliding ones merge into larger
    # clusters (means over 3 paired seeds, same lengths in both models; measured
    # 60 against 27 wires in the largest cluster, and the sliding one larger in
    # 7 of seeds 0-7; at t = 16, 4 seeds: 72 against 34)
    base = cp.preset("paper", rows=10, cols=10, boundary="free", t_max=14.0)
    largest = {}
    for model in ("welded", "sliding"):
        sizes = []
        for seed in range(3):
            run = cp.simulate_etch(base.replace(contact_model=model), rng=seed, times=[14.0])
            sizes.append(cp.cluster_stats(run.edges(14.0), 10, 10, boundary="free").largest)
        largest[model] = np.mean(sizes)
    assert largest["sliding"] > 1.3 * largest["welded"]


@pytest.mark.parametrize("k, times, min_contacts", [
    # run 19: a cascade that closes contacts in an over-constrained, close-packed
    # cluster while the others carry large loads; without the least-squares
    # contact forces at the start of each relaxation and after each new contact,
    # a contact sits 0.1 nm off D0 from t = 11 on (smallest gap 0.061 nm, measured)
    (19, (11.0, 12.0), 400),
    # run 7: with contacts 100x softer (MechanicsOptions.contact_stiffness 1e6) wires of row 1 that
    # touch two ring wires each close contacts with their neighbours while the
    # existing ones are deformed by their changing load, at t = 14 a set that
    # cannot all sit at D0, and one stays 0.028 nm off from t = 15 (measured)
    (7, (15.0,), 450),
])
@pytest.mark.slow
def test_contacts_of_close_packed_clusters_stay_at_the_contact_distance(k, times,
                                                                        min_contacts):
    # runs of `condperc run --preset paper --rng 1`; the model's bound is 1e-3 nm
    seed = np.random.SeedSequence(np.random.SeedSequence(1).entropy, spawn_key=(k,))
    params = cp.preset("paper", t_max=times[-1])
    run = cp.simulate_etch(params, rng=np.random.default_rng(seed), times=times)
    for t in run.times:
        gaps = all_gaps(run, t)
        e = run.edges(t)
        assert len(e) > min_contacts
        assert np.abs(gaps[e[:, 0], e[:, 1]] - params.contact_distance).max() <= 1e-12
        assert gaps.min() >= params.contact_distance - 1e-12
