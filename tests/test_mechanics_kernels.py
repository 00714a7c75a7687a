"""The compiled helpers of the mechanics against the NumPy/SciPy code they replace.

Each kernel claims the same result bit for bit (so that the etch histories
do not change); the references are the library calls it replaces.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from condperc.mechanics._kernels import _pairwise_sum, neighbour_pairs, spring_terms


@pytest.mark.parametrize("periodic", [False, True])
def test_neighbour_pairs_match_kdtree(periodic):
    rng = np.random.default_rng(3)
    n, pitch, radius = 30, 3.0, 7.2
    r, c = np.divmod(np.arange(n * n), n)
    x = np.column_stack((c, r)) * pitch + rng.normal(0.0, 0.8, (n * n, 2))
    box = np.full(2, n * pitch) if periodic else np.zeros(2)
    tree = cKDTree(np.mod(x, box), boxsize=box) if periodic else cKDTree(x)
    ref = tree.query_pairs(radius, output_type="ndarray")
    ref = ref[np.lexsort((ref[:, 1], ref[:, 0]))]
    pi, pj = neighbour_pairs(x, radius, box[0], box[1])
    # reference: scipy's k-d tree, sorted lexicographically (the list's order)
    np.testing.assert_array_equal(np.column_stack((pi, pj)), ref)


def test_pairwise_sum_is_numpy_sum():
    rng = np.random.default_rng(4)
    for n in [0, 1, 7, 8, 9, 127, 128, 129, 300, 1000, 4099, 20000]:
        a = rng.standard_normal(n) * np.exp(3.0 * rng.standard_normal(n))
        # reference: np.sum itself; equality, not closeness, is the claim
        assert _pairwise_sum(a) == np.sum(a)


def test_spring_terms_match_numpy():
    rng = np.random.default_rng(5)
    u = rng.standard_normal((500, 2))
    wires = np.sort(rng.choice(500, 260, replace=False))
    kappa = rng.uniform(1.0, 1.5, 260) ** -3
    energy, grad = spring_terms(u, wires, kappa, True)
    uu = u[wires]
    # reference: the NumPy expressions of the linear cantilever energy it replaces
    assert energy == 0.5 * float(np.sum(kappa * np.einsum("ij,ij->i", uu, uu)))
    np.testing.assert_array_equal(grad, kappa[:, None] * uu)


def test_contact_normal_equations_equal_the_sparse_products():
    # J J^T and J g built by hand with scipy.sparse from the definition (row a
    # of J: +n_a on the first tip's row, -n_a on the second's, none if held)
    import scipy.sparse as sp

    from condperc.mechanics._kernels import add_contact_forces, contact_normal_equations

    nrow, m = 9, 14
    rng, _, ri, rj = _contact_rows(3, nrow, m)
    ang = rng.uniform(0, 2 * np.pi, m)
    n = np.column_stack([np.cos(ang), np.sin(ang)])
    grad = rng.standard_normal((nrow, 2))
    r, c, v = [], [], []
    for a in range(m):
        for row, s in ((ri[a], 1.0), (rj[a], -1.0)):
            if row >= 0:
                r += [a, a]
                c += [2 * row, 2 * row + 1]
                v += [s * n[a, 0], s * n[a, 1]]
    jac = sp.csr_matrix((v, (r, c)), shape=(m, 2 * nrow))
    rows, cols, vals, rhs = contact_normal_equations(ri, rj, n, grad, nrow)
    got = sp.csr_matrix((vals, (rows, cols)), shape=(m, m)).toarray()
    assert len(set(zip(rows.tolist(), cols.tolist(), strict=True))) == rows.size  # no duplicates
    np.testing.assert_allclose(got, (jac @ jac.T).toarray(), rtol=0, atol=1e-15)
    np.testing.assert_allclose(rhs, jac @ grad.ravel(), rtol=0, atol=1e-14)
    force = rng.standard_normal(m)
    np.testing.assert_allclose(add_contact_forces(ri, rj, n, force, grad).ravel(),
                               grad.ravel() + jac.T @ force, rtol=0, atol=1e-14)


def test_csc_pattern_matches_unique():
    # reference: the CSC pattern np.unique gives on column-major keys, which the
    # kernel replaces; triplets with duplicates, in no order, and empty columns
    from condperc.mechanics._kernels import csc_pattern

    rng = np.random.default_rng(5)
    m = 40
    rows = rng.integers(0, m, 900)
    cols = rng.integers(0, m - 3, 900)
    uniq, slot = np.unique(cols * m + rows, return_inverse=True)
    indptr, indices, got = csc_pattern(rows, cols, m)
    np.testing.assert_array_equal(got, slot)
    np.testing.assert_array_equal(indices, uniq % m)
    np.testing.assert_array_equal(indptr, np.searchsorted(uniq // m, np.arange(m + 1)))
    assert indptr.dtype == indices.dtype == np.int32


def _dense_hessian(h_s, qi, qj, h_p):
    """The Hessian that assemble_hessian's triplets describe, as a dense matrix."""
    from condperc.mechanics._kernels import assemble_hessian

    m = 2 * h_s.shape[0]
    rows, cols, vals = assemble_hessian(h_s, qi, qj, h_p)
    return np.bincount(rows * m + cols, vals, minlength=m * m).reshape(m, m)


def test_hessian_bound_is_exact_for_one_free_pair():
    # two free wires, cantilevers kappa, one pair block diag(beta, tau) with
    # beta < 0: the relative motion along the pair has curvature kappa + 2 beta,
    # the lowest eigenvalue, which is what the bound gives (worked by hand)
    from condperc.mechanics._kernels import hessian_lower_bound

    kappa, beta, tau = 1.3, -5.0, 0.2
    h_s = np.array([[kappa, 0.0, kappa]] * 2)
    h_p = np.array([[beta, 0.0, tau]])
    qi, qj = np.array([0]), np.array([1])
    low = hessian_lower_bound(h_s, qi, qj, h_p)
    assert low == pytest.approx(kappa + 2 * beta, rel=1e-14)
    assert np.linalg.eigvalsh(_dense_hessian(h_s, qi, qj, h_p)).min() == pytest.approx(
        kappa + 2 * beta, rel=1e-12)


def test_hessian_bound_holds_and_its_damping_factorises():
    # random sparse pair blocks, some indefinite, some pairs with a held partner
    # (-1): the bound never exceeds the true lowest eigenvalue (numpy's eigvalsh),
    # and H + sigma I at the damping it gives is positive definite (a Cholesky
    # factorisation succeeds)
    from condperc.mechanics._kernels import hessian_lower_bound

    rng = np.random.default_rng(11)
    for _ in range(20):
        nb, p = 12, 30
        kappa = rng.uniform(0.5, 2.0, nb)
        h_s = np.column_stack((kappa, np.zeros(nb), kappa))
        qi = rng.integers(-1, nb, p)
        qj = rng.integers(0, nb, p)
        qi[qi == qj] = -1
        a = rng.standard_normal((p, 2, 2)) * np.exp(2.0 * rng.standard_normal((p, 1, 1)))
        b = 0.5 * (a + a.transpose(0, 2, 1))
        h_p = np.column_stack((b[:, 0, 0], b[:, 0, 1], b[:, 1, 1]))
        low = hessian_lower_bound(h_s, qi, qj, h_p)
        h = _dense_hessian(h_s, qi, qj, h_p)
        assert low <= np.linalg.eigvalsh(h).min() + 1e-12 * np.abs(h).max()
        sigma = max(0.0, -low) * (1 + 1e-6) + 1e-9
        np.linalg.cholesky(h + sigma * np.eye(2 * nb))  # raises unless positive definite


def test_contact_rates_kernel_matches_numpy():
    # the compiled distances and rates of the sliding line search equal the NumPy
    # expressions of the same formulas to the last bit (open and periodic boxes;
    # held tips, row -1, contribute no step), so the line search is unchanged
    from condperc.mechanics._kernels import contact_rates

    rng = np.random.default_rng(7)
    sites = rng.uniform(0.0, 20.0, (30, 2))
    u = rng.normal(0.0, 0.3, (30, 2))
    ci, cj = rng.integers(0, 30, 40), rng.integers(0, 30, 40)
    keep = ci != cj
    ci, cj = ci[keep], cj[keep]
    row = np.full(30, -1)
    moving = np.flatnonzero(rng.random(30) < 0.7)
    row[moving] = np.arange(moving.size)
    d = rng.normal(0.0, 0.1, (moving.size, 2))
    for box in ((0.0, 0.0), (20.0, 20.0)):
        r, dr = contact_rates(ci, cj, row, sites, u, d, box[0], box[1])
        sep = (sites[ci] - sites[cj]) + (u[ci] - u[cj])
        if box[0] > 0:
            sep -= np.array(box) * np.rint(sep / np.array(box))
        r0 = np.hypot(sep[:, 0], sep[:, 1])
        di, dj = row[ci], row[cj]
        rel = np.where(di[:, None] >= 0, d[np.maximum(di, 0)], 0.0) - np.where(
            dj[:, None] >= 0, d[np.maximum(dj, 0)], 0.0)
        assert np.array_equal(r, r0)
        assert np.array_equal(dr, np.einsum("ij,ij->i", sep, rel) / r0)


def test_is_member_is_isin():
    from condperc.mechanics._sliding import is_member

    rng = np.random.default_rng(3)
    for n in (0, 1, 7, 300):
        table = rng.integers(0, 500, n)
        keys = rng.integers(-10, 510, 400)
        assert np.array_equal(is_member(keys, table), np.isin(keys, table))


# -- the fused kernels of the sliding iteration, against the NumPy expressions
# they replace in condperc.mechanics._sliding (equality, not closeness)


def _sliding_case(seed, periodic=False, nwire=40, npair=120):
    """Random tips, pairs (some contacts, some with a held tip) and row numbers."""
    rng = np.random.default_rng(seed)
    sites = rng.uniform(0.0, 20.0, (nwire, 2))
    u = rng.normal(0.0, 0.3, (nwire, 2))
    pi, pj = rng.integers(0, nwire, npair), rng.integers(0, nwire, npair)
    keep = pi != pj
    pi, pj = np.minimum(pi, pj)[keep], np.maximum(pi, pj)[keep]
    active = np.sort(rng.choice(nwire, 3 * nwire // 4, replace=False))
    row = np.full(nwire, -1)
    row[active] = np.arange(active.size)
    moving = (row[pi] >= 0) | (row[pj] >= 0)
    pi, pj = pi[moving], pj[moving]
    contact = rng.random(pi.size) < 0.3
    box = (20.0, 20.0) if periodic else (0.0, 0.0)
    return rng, sites, u, pi, pj, active, row, contact, box


def test_max_abs_is_numpy_max_abs():
    from condperc.mechanics._kernels import max_abs

    rng = np.random.default_rng(2)
    for shape in [(1,), (7,), (30, 2), (1, 2)]:
        a = rng.standard_normal(shape)
        # reference: the reduction it replaces
        assert max_abs(a) == float(np.max(np.abs(a)))
        a.flat[-1] = np.inf
        assert max_abs(a) == np.inf
        a.flat[0] = np.nan
        assert np.isnan(max_abs(a)) and np.isnan(np.max(np.abs(a)))
    assert max_abs(np.zeros((0, 2))) == 0.0


@pytest.mark.parametrize("periodic", [False, True])
def test_sliding_evaluate_is_springs_plus_pairs(periodic):
    from condperc.mechanics._kernels import sliding_evaluate, sliding_terms

    rng, sites, u, pi, pj, active, row, contact, box = _sliding_case(8, periodic)
    kappa = rng.uniform(1.0, 1.5, active.size) ** -3
    coef = rng.uniform(0.0, 0.1, pi.size)
    tension = np.where(contact, rng.normal(0.0, 0.5, pi.size), 0.0)
    tangent = rng.standard_normal((pi.size, 2))
    for k_f in (0.0, 0.7):
        for want in (False, True):
            pairs = (pi, pj, contact, sites)
            terms = (box[0], box[1], coef, 0.5, 0.6, 40.0, tension, 400.0, 3.0, 1.0, want, row)
            energy, grad, hess, gap, gmax = sliding_evaluate(u, active, kappa, *pairs, *terms,
                                                             k_f, tangent)
            # reference: _System.evaluate's sums of the two kernels' terms
            e_s, g_s = spring_terms(u, active, kappa, True)
            e_p, g_p, h_p, gap_p = sliding_terms(*pairs, u, *terms, active.size, k_f, tangent)
            assert energy == e_s + e_p
            np.testing.assert_array_equal(grad, g_s + g_p)
            np.testing.assert_array_equal(hess, h_p)
            np.testing.assert_array_equal(gap, gap_p)
            assert gmax == float(np.max(np.abs(g_s + g_p)))


def test_open_gap_min_answers_the_open_pair_tests():
    from condperc.mechanics._kernels import open_gap_min

    rng = np.random.default_rng(4)
    gap = rng.uniform(0.0, 1.0, 50)
    gap[3] = np.nan
    contact = rng.random(50) < 0.4
    for x in np.concatenate((gap, [-1.0, 0.5, 2.0])):
        # reference: the mask tests of the line search
        assert (open_gap_min(gap, contact) < x) == bool(np.any(~contact & (gap < x)))
    assert open_gap_min(gap, np.ones(50, bool)) == np.inf


def test_cluster_stops_match_minimum_at():
    from condperc.mechanics._kernels import cluster_stops

    rng = np.random.default_rng(6)
    n = 30
    label = rng.integers(0, 8, n)
    pi, pj = rng.integers(0, n, 80), rng.integers(0, n, 80)
    active_label = label[np.sort(rng.choice(n, 20, replace=False))]
    for alpha in (0.01, 0.3, 1.0):
        frac = np.where(rng.random(80) < 0.3, rng.uniform(0.0, 1.0, 80), np.inf)
        steps, low, high = cluster_stops(frac, alpha, pi, pj, label, active_label, n)
        # reference: the NumPy version of the line search's stops
        hits = np.flatnonzero(frac <= alpha)
        stop = np.full(n, alpha)
        np.minimum.at(stop, label[pi[hits]], frac[hits])
        np.minimum.at(stop, label[pj[hits]], frac[hits])
        ref = stop[active_label]
        np.testing.assert_array_equal(steps, ref)
        assert (low, high) == (ref.min(), ref.max())


@pytest.mark.parametrize("periodic", [False, True])
def test_trial_point_matches_numpy(periodic):
    from condperc.mechanics._kernels import contact_mismatch, trial_point

    rng, sites, u, pi, pj, active, row, contact, box = _sliding_case(9, periodic)
    ci, cj = pi[contact], pj[contact]
    u0 = u[active]
    d = rng.normal(0.0, 0.2, (active.size, 2))
    end = np.where(row[ci] >= 0, row[ci], row[cj])
    r0, dr = rng.uniform(0.5, 0.7, ci.size), rng.normal(0.0, 0.1, ci.size)
    steps = rng.uniform(0.0, 1.6, active.size)
    got = u.copy()
    length, n, c, worst = trial_point(got, active, u0, steps, d, end, r0, dr, ci, cj, sites,
                                      box[0], box[1])
    # reference: the NumPy expressions of the trial point and contact_mismatch there
    ref = u.copy()
    ref[active] = u0 + steps[:, None] * d
    ref_length = r0 + np.minimum(steps[end], 1.0) * dr
    np.testing.assert_array_equal(got, ref)
    np.testing.assert_array_equal(length, ref_length)
    ref_n, ref_c, ref_worst = contact_mismatch(ci, cj, sites, ref, box[0], box[1], ref_length)
    np.testing.assert_array_equal(n, ref_n)
    np.testing.assert_array_equal(c, ref_c)
    assert worst == ref_worst


def test_hessian_values_are_bincount_of_the_triplets():
    from condperc.mechanics._kernels import assemble_hessian, csc_pattern, hessian_values

    rng = np.random.default_rng(12)
    nb, p = 15, 50
    h_s = rng.standard_normal((nb, 3))
    qi = rng.integers(-1, nb, p)
    qj = rng.integers(0, nb, p)
    qi[qi == qj] = -1
    h_p = rng.standard_normal((p + 10, 3)) * np.exp(3.0 * rng.standard_normal((p + 10, 1)))
    keep = np.sort(rng.choice(p + 10, p, replace=False))
    m = 2 * nb
    rows, cols, vals = assemble_hessian(h_s, qi, qj, h_p[keep])
    _, _, slot = csc_pattern(rows, cols, m)
    # reference: _Hessian's bincount of the assembled triplets, dense and CSC
    for index, size in ((rows * m + cols, m * m), (slot, slot.max() + 1)):
        got = hessian_values(h_s, qi, qj, h_p, keep, index, size)
        np.testing.assert_array_equal(got, np.bincount(index, vals, minlength=size))


def _contact_rows(seed, nrow=9, m=14):
    rng = np.random.default_rng(seed)
    pairs = set()
    while len(pairs) < m:
        i, j = sorted(rng.choice(nrow + 3, 2, replace=False))
        pairs.add((int(i), int(j)))
    ends = np.array(sorted(pairs))
    ri = np.where(ends[:, 0] < nrow, ends[:, 0], -1)  # rows >= nrow: held tips
    rj = np.where(ends[:, 1] < nrow, ends[:, 1], -1)
    return rng, ends, ri, rj


def test_contact_gram_is_the_shifted_normal_matrix():
    import scipy.sparse as sp

    from condperc.mechanics._kernels import contact_gram, contact_normal_equations, csc_pattern

    rng, _, ri, rj = _contact_rows(3)
    nrow, m = 9, ri.size
    ang = rng.uniform(0, 2 * np.pi, m)
    n = np.column_stack([np.cos(ang), np.sin(ang)])
    # reference: the projector's NumPy assembly of J J^T + shift I, and the
    # CSC matrix scipy makes of the triplets
    rows, cols, vals, _ = contact_normal_equations(ri, rj, n, np.zeros((nrow, 2)), nrow)
    shift_ref = 1e-12 * float(vals[:m].max())
    ref = np.zeros((m, m))
    ref[rows, cols] = vals
    ref[np.arange(m), np.arange(m)] += shift_ref
    none = np.zeros(0, np.int64)
    shift, normal = contact_gram(ri, rj, n, nrow, True, none, np.zeros(0))
    assert shift == shift_ref
    np.testing.assert_array_equal(normal, ref)
    indptr, indices, slot = csc_pattern(rows, cols, m)
    data = np.full(indices.size, np.nan)
    shift, normal = contact_gram(ri, rj, n, nrow, False, slot, data)
    assert shift == shift_ref and normal.shape == (0, 0)
    coo = sp.csc_matrix((vals, (rows, cols)), shape=(m, m))
    for a, b in ((data, coo.data), (indices, coo.indices), (indptr, coo.indptr)):
        np.testing.assert_array_equal(a, b)


def test_projector_csc_is_the_matrix_of_the_triplets():
    # the tension estimate's sparse J J^T in the projector's pattern equals the
    # matrix scipy converts from the triplets (the same arrays for SuperLU)
    import scipy.sparse as sp

    from condperc.mechanics._kernels import contact_normal_equations
    from condperc.mechanics._sliding import _Projector

    class _Model:  # what _Projector reads of a model
        class options:
            sliding_dense_max = 4

    rng, ends, ri, rj = _contact_rows(7, nrow=20, m=30)
    row = np.where(np.arange(23) < 20, np.arange(23), -1)
    projector = _Projector(_Model(), row, 20, ends[:, 0], ends[:, 1])
    ang = rng.uniform(0, 2 * np.pi, ri.size)
    n = np.column_stack([np.cos(ang), np.sin(ang)])
    rows, cols, vals, _ = contact_normal_equations(ri, rj, n, np.zeros((20, 2)), 20)
    got = projector.csc(vals)
    ref = sp.csc_matrix((vals, (rows, cols)), shape=(ri.size, ri.size))
    for a, b in ((got.data, ref.data), (got.indices, ref.indices), (got.indptr, ref.indptr)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("periodic", [False, True])
def test_contact_least_squares_matches_numpy(periodic):
    from condperc.mechanics._kernels import contact_least_squares, contact_normal_equations

    _, ends, _, _ = _contact_rows(5, nrow=30, m=25)
    rng = np.random.default_rng(5)
    ci, cj = ends[:, 0], ends[:, 1]
    nwire, nrow = 33, 30
    sites = rng.uniform(0.0, 20.0, (nwire, 2))
    u = rng.normal(0.0, 0.3, (nwire, 2))
    row = np.where(np.arange(nwire) < nrow, np.arange(nwire), -1)
    grad = rng.standard_normal((nrow, 2))
    box = (20.0, 20.0) if periodic else (0.0, 0.0)
    rest = 0.55
    got = contact_least_squares(ci, cj, row, sites, u, box[0], box[1], rest, grad, nrow, True)
    # reference: the NumPy expressions of _estimate_tensions
    sep = (sites[ci] - sites[cj]) + (u[ci] - u[cj])
    if box[0] > 0:
        sep -= np.array(box) * np.rint(sep / np.array(box))
    r = np.hypot(sep[:, 0], sep[:, 1])
    n = sep / r[:, None]
    ri, rj = row[ci], row[cj]
    m = ci.size
    rows, cols, vals, rhs = contact_normal_equations(ri, rj, n, grad, nrow)
    vals[:m] += 1e-12 * float(vals[:m].max())
    normal = np.zeros((m, m))
    normal[rows, cols] = vals
    for a, b in zip(got, (n, ri, rj, r - rest, rows, cols, vals, rhs, normal), strict=True):
        np.testing.assert_array_equal(a, b)
    sparse = contact_least_squares(ci, cj, row, sites, u, box[0], box[1], rest, grad, nrow,
                                   False)
    assert sparse[-1].shape == (0, 0)
    np.testing.assert_array_equal(sparse[6], vals)


@pytest.mark.parametrize("periodic", [False, True])
def test_step_setup_matches_numpy(periodic):
    from condperc.mechanics._kernels import contact_rates, sliding_fractions, step_setup

    rng, sites, u, pi, pj, active, row, contact, box = _sliding_case(10, periodic)
    ci, cj = pi[contact], pj[contact]
    grad = rng.standard_normal((active.size, 2))
    d = rng.normal(0.0, 0.5, (active.size, 2))
    grad[:4] = -0.0  # signed zeros: einsum's sums start from +0
    d[2:6, 1] = 0.0
    u0, frac, r0, dr, gd = step_setup(u, active, grad, d, pi, pj, contact, sites, row,
                                      box[0], box[1], 0.6, 0.8, ci, cj)
    # reference: the line search's NumPy expressions and the two kernels it calls
    np.testing.assert_array_equal(u0, u[active])
    np.testing.assert_array_equal(frac, sliding_fractions(pi, pj, contact, sites, u, d, row,
                                                          box[0], box[1], 0.6, 0.8))
    ref_r0, ref_dr = contact_rates(ci, cj, row, sites, u, d, box[0], box[1])
    np.testing.assert_array_equal(r0, ref_r0)
    np.testing.assert_array_equal(dr, ref_dr)
    ref = np.einsum("ij,ij->i", grad, d)
    assert np.array_equal(gd.view(np.int64), ref.view(np.int64))  # bits, signs of zeros


def test_mean_stiffness_is_numpy_mean():
    from condperc.mechanics._kernels import mean_stiffness

    rng = np.random.default_rng(13)
    for n in (1, 5, 8, 9, 130, 1000):
        h_s = rng.uniform(0.2, 3.0, (n, 3)) ** -3
        # reference: _System.damping_scale's NumPy expression
        assert mean_stiffness(h_s) == float(np.mean(h_s[:, 0] + h_s[:, 2])) / 2.0


def test_contacts_among_is_is_member():
    from condperc.mechanics._kernels import contacts_among
    from condperc.mechanics._sliding import is_member

    rng = np.random.default_rng(14)
    n = 50
    pi = rng.integers(0, n - 1, 300)
    pj = pi + rng.integers(1, 5, 300)
    keys = pi * n + pj
    for size in (0, 1, 40, 200):
        table = rng.permutation(np.concatenate((rng.choice(keys, size),
                                                rng.integers(0, n * n, size))))
        key, contact, idx, ci, cj = contacts_among(pi, pj, n, table)
        # reference: the NumPy version in _System.update
        ref = is_member(keys, table)
        np.testing.assert_array_equal(key, keys)
        np.testing.assert_array_equal(contact, ref)
        np.testing.assert_array_equal(idx, np.flatnonzero(ref))
        np.testing.assert_array_equal(ci, pi[ref])
        np.testing.assert_array_equal(cj, pj[ref])


def test_same_bits_tells_signed_zeros_and_nans_apart():
    from condperc.mechanics._kernels import same_bits

    rng = np.random.default_rng(15)
    a = rng.standard_normal((20, 2))
    a[3, 1] = 0.0
    # reference: equality of the bit patterns
    assert same_bits(a, a.copy())
    for value in (-0.0, np.nextafter(a[5, 0], np.inf), np.nan):
        b = a.copy()
        b[3 if value == 0 else 5, 1 if value == 0 else 0] = value
        assert not same_bits(a, b)
    assert not same_bits(a, a[:19])
    nan = a.copy()
    nan[0, 0] = np.nan
    assert not same_bits(nan, nan.copy())  # NaN: never "the same state"


def test_kept_evaluation_is_a_fresh_one():
    # the sliding system returns its last evaluation with the Hessian when
    # asked at the same state; reference: a new system evaluating from scratch
    import condperc as cp
    from condperc.mechanics._model import ArrayModel
    from condperc.mechanics._relax import ContactLog
    from condperc.mechanics._sliding import _System

    params = cp.preset("paper", contact_model="sliding", rows=4, cols=4, boundary="free")
    rng = np.random.default_rng(16)
    model = ArrayModel(params, rng.uniform(0.85, 1.0, 16))
    model.set_time(9.0)
    u = 0.05 * rng.standard_normal((16, 2))
    u[1] = u[0] + np.array([model.two_r + model.d0 - model.pitch, 0.0])
    model.update_list(u, force=True)
    contacts = ContactLog()
    contacts.add(0, 1, 9.0)
    system = _System(model, contacts, np.arange(16), False, {0 * 16 + 1: 0.3})

    def fresh():
        other = _System(model, contacts, np.arange(16), False, system.tensions)
        other.tension = system.tension.copy()
        return other.terms(model, u)

    def same(a, b):
        assert a[0] == b[0] and a[5] == b[5]
        for x, y in zip(a[1:5], b[1:5], strict=True):
            np.testing.assert_array_equal(x, y)

    first = system.terms(model, u)
    assert system.terms(model, u, want_hessian=False) is first  # kept
    same(first, fresh())
    u[5, 0] += 1e-3  # moved in place: evaluated again
    moved = system.terms(model, u)
    assert moved is not first
    same(moved, fresh())
    system.tension = system.tension * 2.0  # new multipliers: evaluated again
    assert system.terms(model, u) is not moved
    same(system.terms(model, u), fresh())


def test_balance_forces_and_updated_tensions_match_numpy():
    from condperc.mechanics._kernels import add_contact_forces, balance_forces, updated_tensions

    rng, _, ri, rj = _contact_rows(17, nrow=12, m=20)
    ang = rng.uniform(0, 2 * np.pi, ri.size)
    n = np.column_stack([np.cos(ang), np.sin(ang)])
    grad = rng.standard_normal((12, 2))
    x = rng.standard_normal(ri.size) * np.exp(2.0 * rng.standard_normal(ri.size))
    # reference: _estimate_tensions' NumPy expressions with delta = -x
    delta = -x
    balanced, left = balance_forces(ri, rj, n, x, grad)
    ref = add_contact_forces(ri, rj, n, delta, grad)
    np.testing.assert_array_equal(balanced, ref)
    assert left == float(np.max(np.abs(ref)))
    tension = rng.standard_normal(40)
    idx = np.sort(rng.choice(40, ri.size, replace=False))
    ext = rng.standard_normal(ri.size) * 1e-3
    for limit in (0.5, 2.0, 1e3):  # positive, as options.tension_limit * k_c is
        new, full = updated_tensions(tension, idx, 700.0, ext, x, limit)
        ref_new = np.clip(tension[idx] + 700.0 * ext + (-x), -limit, limit)
        assert np.array_equal(new.view(np.int64), ref_new.view(np.int64))  # bits
        ref_full = np.zeros(40)
        ref_full[idx] = ref_new
        assert np.array_equal(full.view(np.int64), ref_full.view(np.int64))
