"""The sliding Hessian's sparsity pattern: the pairs within reach, not every listed pair.

The neighbour list holds every pair within the interaction cut-off plus a
skin of 2 g0, so that it lasts while the tips move; the Hessian's pattern
holds only the pairs within the cut-off plus ``hessian_margin``.  What is
left out must be exactly zero (the attraction is switched off beyond the
cut-off), so the factorised matrix is the same and only its fill changes;
a pair left out that comes within the cut-off makes the pattern again.
The references: the full pattern (``hessian_margin`` 1e9, every listed
pair, what runs recorded without the field were made with) and the
geometry of the square lattice (the diagonal pairs' gap is
sqrt(2) pitch - 2R = 3.07 g0 at the paper's dimensions, beyond the reach
of 2.5 + 0.5 g0).
"""

from __future__ import annotations

import numpy as np
import pytest

import condperc as cp
from condperc.mechanics import MechanicsOptions
from condperc.mechanics._kernels import blocks_zero
from condperc.mechanics._model import ArrayModel
from condperc.mechanics._relax import ContactLog
from condperc.mechanics._sliding import _Hessian, _System

PARAMS = cp.preset("paper", rows=6, cols=6, boundary="free", contact_model="sliding")


def _system(margin: float, u: np.ndarray):
    # sparse factorisations at every size, so that the pattern is CHOLMOD's
    options = MechanicsOptions(hessian_margin=margin, sliding_dense_max=0)
    model = ArrayModel(PARAMS, np.linspace(0.85, 1.0, PARAMS.n_wires), options)
    model.set_time(6.0)
    model.update_list(u, force=True)
    system = _System(model, ContactLog(), np.arange(model.n), False, {})
    return model, system


def _hessian(model, system, u):
    _, grad, h_s, h_p, gap = system.evaluate(model, u)
    return _Hessian(system, h_s, h_p, gap), grad


def _displaced(seed=3):
    return 0.01 * np.random.default_rng(seed).standard_normal((PARAMS.n_wires, 2))


def test_blocks_zero_is_numpy_all_zero():
    rng = np.random.default_rng(0)
    h_p = rng.standard_normal((20, 3))
    h_p[[2, 5, 9]] = 0.0
    for rows in ([2, 5, 9], [2, 3], [], [9, 5, 2, 0]):
        rows = np.array(rows, np.int64)
        assert blocks_zero(h_p, rows) == bool(np.all(h_p[rows] == 0.0))
    h_p[5, 1] = -0.0  # a signed zero is zero
    assert blocks_zero(h_p, np.array([5], np.int64))


def test_pattern_leaves_out_the_listed_pairs_beyond_reach():
    u = _displaced()
    model, system = _system(0.5, u)
    hess, _ = _hessian(model, system, u)
    pattern = hess.pattern
    gap = system.evaluate(model, u)[4]
    reach = model.g_on + model.width + 0.5
    assert reach == pytest.approx(3.0)  # 25 nm cut-off plus 5 nm, over g0 = 10 nm
    np.testing.assert_array_equal(np.sort(np.concatenate((pattern.keep, pattern.out))),
                                  np.arange(system.pi.size))
    assert np.all(gap[pattern.keep] < reach) and np.all(gap[pattern.out] >= reach)
    # the lattice's diagonal pairs (gap 3.07 g0 at rest, 0.01 g0 moves) are
    # listed but out of reach; the lattice neighbours (1 g0) are in it
    diagonal = np.abs(model.sites[system.pi] - model.sites[system.pj]).min(axis=1) > 0.5
    assert diagonal[pattern.out].all() and diagonal.sum() == pattern.out.size
    full = _hessian(*_system(1e9, u), u)[0].pattern
    assert full.out.size == 0 and full.keep.size == system.pi.size
    assert pattern.matrix.nnz < full.matrix.nnz


def test_tight_pattern_solves_the_same_system():
    u = _displaced()
    tight, grad = _hessian(*_system(0.5, u), u)
    full, grad_full = _hessian(*_system(1e9, u), u)
    np.testing.assert_array_equal(grad, grad_full)
    np.testing.assert_array_equal(tight.a.toarray(), full.a.toarray())
    # at t = 6 the attraction of the lattice neighbours beats the cantilevers:
    # damped steps, at and above the damping that makes the matrix positive definite
    assert tight.solve(-grad, 0.0) is None and full.solve(-grad, 0.0) is None
    safe = full.safe_damping()
    assert tight.safe_damping() == safe
    for sigma in (safe, 4.0 * safe):
        d_tight = tight.solve(-grad, sigma)
        d_full = full.solve(-grad, sigma)
        np.testing.assert_allclose(d_tight, d_full, rtol=1e-10, atol=1e-14)


def test_a_pair_coming_within_the_cutoff_makes_the_pattern_again():
    u = _displaced()
    model, system = _system(0.5, u)
    first = _hessian(model, system, u)[0].pattern
    # the same state again: the pattern (and its symbolic factorisation) is kept
    assert _hessian(model, system, u)[0].pattern is first
    # wires 0 and 7 are diagonal neighbours, left out: pull them to 2 g0
    k = int(np.flatnonzero((system.pi == 0) & (system.pj == 7))[0])
    assert k in first.out
    pull = (model.sites[7] - model.sites[0]) / np.sqrt(2.0) * 0.55 / model.pitch
    u[0] += pull
    u[7] -= pull
    hess, _ = _hessian(model, system, u)
    assert hess.pattern is not first and k in hess.pattern.keep
    assert system.evaluate(model, u)[4][k] < model.g_on + model.width
    # and the matrix is the full one
    full = _hessian(*_system(1e9, u), u)[0]
    np.testing.assert_array_equal(hess.a.toarray(), full.a.toarray())


def test_margin_must_not_be_negative():
    with pytest.raises(cp.ParameterError, match="hessian_margin: must be a non-negative"):
        MechanicsOptions(hessian_margin=-0.1)
    assert MechanicsOptions(hessian_margin=0.0).hessian_margin == 0.0


def test_non_positive_pivots_count_and_locate_the_unstable_modes():
    # at t = 3 the lattice is stable; pulling wires 14 and 15 (neighbours in
    # a row) to a gap of 0.05 g0 makes their attraction beat the cantilevers
    u = _displaced()
    model, system = _system(0.5, u)
    model.set_time(3.0)
    system.at_time(model, ContactLog(), {})
    hess, grad = _hessian(model, system, u)
    assert hess.solve(-grad, 0.0) is not None and hess.unstable_wires().size == 0
    close = 0.5 * (model.pitch - model.two_r - 0.05)
    u[14, 0] += close
    u[15, 0] -= close
    hess, grad = _hessian(model, system, u)
    assert hess.solve(-grad, 0.0) is None
    rows = hess.unstable_wires()
    # Sylvester's law of inertia: as many non-positive pivots as negative eigenvalues
    w, v = np.linalg.eigh(hess.a.toarray())
    negative = int(np.sum(w < 0))
    assert negative >= 1 and int(np.sum(hess.pivots <= 0)) == negative
    # and on the wires where those eigenvectors live
    amplitude = np.hypot(v[0::2, :negative], v[1::2, :negative]).max(axis=1)
    support = np.flatnonzero(amplitude > 0.1 * amplitude.max())
    assert set(system.active[rows]) <= set(support) and set(support) <= {14, 15}
