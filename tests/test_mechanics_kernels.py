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
