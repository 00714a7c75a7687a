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

    rng = np.random.default_rng(3)
    nrow, m = 9, 14
    pairs = set()
    while len(pairs) < m:
        i, j = sorted(rng.choice(nrow + 3, 2, replace=False))
        pairs.add((int(i), int(j)))
    ends = np.array(sorted(pairs))
    ri = np.where(ends[:, 0] < nrow, ends[:, 0], -1)  # rows >= nrow: held tips
    rj = np.where(ends[:, 1] < nrow, ends[:, 1], -1)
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
