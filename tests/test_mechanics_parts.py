"""The bookkeeping that lets large arrays relax snap by snap (condperc.mechanics).

Arrays of 4096 wires and more find the pairs of a set of wires through a
per-wire adjacency and relax each snap on a model of its region alone
(``ArrayModel.subset``).  References: the one-pass pair selection these
replace (``select_pairs``), a brute-force bundle labelling, and brute-force
geometry (``scipy.spatial.cKDTree``) for the snapshots of a 64 x 64 run.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

import condperc as cp
from condperc.mechanics import MechanicsOptions, _relax
from condperc.mechanics._kernels import select_pairs
from condperc.mechanics._model import ArrayModel


def _model_with_list(rows, cols, seed, boundary="rigid"):
    params = cp.preset("paper", contact_model="welded", rows=rows, cols=cols, boundary=boundary)
    rng = np.random.default_rng(seed)
    model = ArrayModel(params, rng.uniform(0.85, 1.0, rows * cols))
    u = rng.normal(0.0, 0.6, (model.n, 2))  # tips well off their sites
    model.update_list(u, force=True)
    return model, rng


@pytest.mark.parametrize("boundary", ["rigid", "periodic"])
def test_pairs_touching_by_adjacency_equals_one_pass_selection(monkeypatch, boundary):
    model, rng = _model_with_list(70, 60, 3, boundary)
    assert model.n >= MechanicsOptions().adjacency_min
    for size in (1, 7, 100, 2000):
        wires = np.sort(rng.choice(model.n, size, replace=False))
        mask = np.zeros(model.n, bool)
        mask[wires] = True
        for both in (False, True):
            expected = select_pairs(model.pi, model.pj, mask, both)
            got = model.pairs_touching(wires, both)
            np.testing.assert_array_equal(got, expected)
    # the scratch flags are left clean, so a second call sees no stale marks
    np.testing.assert_array_equal(model.pairs_touching(wires[:1], True), [])
    # neighbours_of: the wires and every listed partner
    w = wires[:5]
    k = select_pairs(model.pi, model.pj, np.isin(np.arange(model.n), w), False)
    np.testing.assert_array_equal(model.neighbours_of(w),
                                  np.union1d(w, np.r_[model.pi[k], model.pj[k]]))


@pytest.mark.parametrize("n", [300, 5000])  # label scans, member lists (member_lists_min)
def test_bundle_members_follow_the_unions(n):
    rng = np.random.default_rng(5)
    assert (n >= MechanicsOptions().member_lists_min) == (_relax.Bundles(np.zeros(n, bool))._members
                                              is not None)
    fixed = rng.random(n) < 0.05
    b = _relax.Bundles(fixed)
    for _ in range(int(0.8 * n)):
        i, j = rng.integers(0, n, 2)
        b.union(int(i), int(j))
    roots = np.unique(b.label)
    for r in roots:
        expected = np.flatnonzero(b.label == r)
        np.testing.assert_array_equal(np.sort(b.members(r)), expected)
        assert b.size[r] == expected.size
        assert b.fixed[r] == fixed[expected].any()
        assert b.label[r] == r  # a root belongs to its own bundle


@pytest.mark.parametrize("n", [300, 5000])  # label scans, member lists (member_lists_min)
def test_bundles_and_contacts_return_to_a_saved_state(n):
    # the time refinement (_run._advance) goes back to an earlier state
    rng = np.random.default_rng(9)
    b, log = _relax.Bundles(rng.random(n) < 0.05), _relax.ContactLog()

    def grow(k):
        for _ in range(k):
            i, j = (int(x) for x in rng.choice(n, 2, replace=False))
            b.union(i, j)
            log.add(i, j, 1.0)

    def snapshot():
        members = {int(r): sorted(b.members(r).tolist()) for r in np.unique(b.label)}
        return (b.label.copy(), b.size.copy(), b.fixed.copy(), members, list(log.items),
                set(log.pairs), {k: sorted(v) for k, v in log.neighbours.items()})

    def same(x, y):
        for a, c in zip(x, y, strict=True):
            assert np.array_equal(a, c) if isinstance(a, np.ndarray) else a == c

    grow(n // 3)
    saved, n_saved, before = b.state(), len(log), snapshot()
    grow(n // 3)
    after_state, after = b.state(), snapshot()
    b.restore(saved)
    log.truncate(n_saved)
    same(snapshot(), before)
    b.restore(after_state)  # a state stays valid after a restore
    for i, j, t in after[4][n_saved:]:
        log.add(i, j, t)
    same(snapshot(), after)


@pytest.mark.parametrize("lists", [False, True])
def test_part_bundles_restrict_the_array_bundles(lists):
    options = MechanicsOptions(member_lists_min=0 if lists else 10**9)
    label = np.array([7, 3, 7, 9, 3, 7])
    fixed = np.array([False, False, False, True, False, True])
    b = _relax._part_bundles(fixed, label, options)
    assert (b._members is not None) == lists
    for r in np.unique(b.label):
        np.testing.assert_array_equal(np.sort(b.members(r)), np.flatnonzero(b.label == r))
    groups = {tuple(np.flatnonzero(b.label == r)) for r in np.unique(b.label)}
    assert groups == {(0, 2, 5), (1, 4), (3,)}
    assert b.fixed[b.label[0]] and not b.fixed[b.label[1]] and b.fixed[b.label[3]]
    assert b.size[b.label[0]] == 3


def test_subset_keeps_units_and_freezes_the_halo():
    model, _ = _model_with_list(70, 60, 4, "periodic")
    model.set_time(7.0)
    wires = np.array([0, 1, 59, 60, 61, 4140, 4199])  # wraps across both box edges
    frozen = np.array([False, False, True, False, False, True, False])
    u = np.zeros((wires.size, 2))
    sub = model.subset(wires, frozen, u)
    assert (sub.l_ref, sub.lam_ref, sub.k_ref) == (model.l_ref, model.lam_ref, model.k_ref)
    np.testing.assert_array_equal(sub.ell, model.ell[wires])
    np.testing.assert_array_equal(sub.fixed, model.fixed[wires] | frozen)
    # unwrapped: each wire within one lattice pitch of the minimum image of wire 0
    d = sub.sites - sub.sites[0]
    assert np.abs(d).max() <= 1.5 * model.pitch
    assert sub.box == (0.0, 0.0) and sub.parent is model


@pytest.mark.slow
def test_large_array_relaxes_by_parts_and_keeps_every_invariant(monkeypatch):
    params = cp.preset("paper", contact_model="welded", rows=64, cols=64, t_max=5.5)
    assert params.n_wires >= MechanicsOptions().extract_min
    calls = []
    original = _relax._relax_part

    def spy(*args):
        calls.append(args[7].size)
        return original(*args)

    monkeypatch.setattr(_relax, "_relax_part", spy)
    run = cp.simulate_etch(params, rng=2, times=[5.0, 5.5])
    assert calls, "no snap was relaxed on a cut-out region"
    assert len(run.contacts) > 50  # first contacts at t = 4.80-4.95 (README)
    for k, t in enumerate(run.times):
        assert run.converged[k]
        x = run.tip_positions(t)
        pairs = cKDTree(x).query_pairs(2 * params.radius + params.wall_gap,
                                       output_type="ndarray")
        gaps = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1) - 2 * params.radius
        tol = MechanicsOptions().contact_eps * params.wall_gap
        assert gaps.min() >= params.contact_distance - tol
        e = run.edges(t)
        ge = np.linalg.norm(x[e[:, 0]] - x[e[:, 1]], axis=1) - 2 * params.radius
        assert np.abs(ge - params.contact_distance).max() <= tol


def test_a_part_that_does_not_converge_hands_back_to_the_whole_array(monkeypatch):
    # A part whose frozen halo holds it off equilibrium (seen at 1000 x 1000,
    # t = 10.45: 332 wires) must not stop the etch: the valid state it
    # reached is kept and the whole array goes on (here every part fails).
    options = MechanicsOptions(extract_min=0, part_iterations=1, iterations_per_wire=0)
    failed = []
    original = _relax._relax_part

    def spy(*args):
        try:
            return original(*args)
        except _relax._PartFailed:
            failed.append(args[3])
            raise

    monkeypatch.setattr(_relax, "_relax_part", spy)
    params = cp.preset("paper", contact_model="welded", rows=10, cols=10, t_max=8.0)
    run = cp.simulate_etch(params, rng=3, options=options)
    assert failed, "no part ran out of iterations"
    # the array clumps regardless: p(8) is about 0.45 in 10 x 10 paper-preset
    # arrays (test_mechanics_invariance: p(8) > 0.3), i.e. 80 of 180 bonds
    assert run.converged.all() and len(run.contacts) > 30
    for k, t in enumerate(run.times):
        x = run.tip_positions(t)
        d = np.linalg.norm(x[:, None] - x[None], axis=-1) - 2 * params.radius
        np.fill_diagonal(d, np.inf)
        assert d.min() >= params.contact_distance - options.contact_eps * params.wall_gap
        unit = (cp.physics.cantilever_stiffness(params.v0 * t * run.length_factors.max(),
                                                params.radius, params.youngs_modulus)
                * params.wall_gap)
        assert run.residual[k] <= params.relax_tolerance * unit


def test_a_failed_part_leaves_the_other_regions_to_parts(monkeypatch):
    # A failed part switches only its own region to whole-array views (which
    # copy every displacement at each trial: minutes per step at 1000 x 1000);
    # parts elsewhere go on in the same step (MechanicsOptions.part_failures).
    original = _relax._relax_part
    attempts = {}  # etch time -> "F" (failed) / "." (relaxed), in order
    bad = {26, 33, 100, 117}  # four wires apart in a 12 x 12 array

    def flaky(model, u, bundles, t, contacts, rng, tol, region, info):
        failed = bool(bad & set(region.tolist()))
        attempts[t] = attempts.get(t, "") + ("F" if failed else ".")
        if failed:
            raise _relax._PartFailed("forced")
        return original(model, u, bundles, t, contacts, rng, tol, region, info)

    monkeypatch.setattr(_relax, "_relax_part", flaky)
    run = cp.simulate_etch(cp.preset("paper", contact_model="welded", rows=12, cols=12,
                                     t_max=8.0), rng=3, options=MechanicsOptions(extract_min=0))
    assert run.converged.all() and len(run.contacts) > 50
    # some step (one relaxation) cut out a part after two had failed
    assert any(len(a.split("F", 2)) == 3 and a.split("F", 2)[2] for a in attempts.values()), \
        attempts
