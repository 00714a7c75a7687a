"""Two pieces of the sliding iteration with answers known in closed form.

``_first_touch`` finds the fraction of a step at which the first open pair
touches: on gaps that are explicit functions of the fraction (a line and
a parabola, whose roots are known) it must return a point below the
contact-detection window's top and above the overlap limit, and in fewer
path evaluations than the bisection it replaced needs for the same window
(one halving per bit: about 13 for a window of 1e-4 of the step).
``_Projector.solve_matrix`` solves the contacts' normal equations with
CHOLMOD; the reference is SuperLU (``scipy.sparse.linalg.spsolve``).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg  # noqa: F401  (sp.linalg)

import condperc as cp
from condperc.mechanics import MechanicsOptions
from condperc.mechanics._kernels import contact_least_squares
from condperc.mechanics._model import ArrayModel
from condperc.mechanics._sliding import _cholmod, _first_touch, _Projector

D0 = 0.0165  # the paper's contact distance over its wall gap


class _Gaps:
    """A stand-in for the line search's path: gaps as functions of the step fraction."""

    def __init__(self, *functions):
        self.functions = functions
        self.calls = 0

    def at(self, steps):
        self.calls += 1
        s = float(np.max(steps))
        return np.array([f(s) for f in self.functions])


@pytest.mark.parametrize("functions, root", [
    # one pair closing linearly from 1 g0 to below contact: root at (1 - d0) / 1.2
    ((lambda s: 1.0 - 1.2 * s,), (1.0 - D0) / 1.2),
    # a parabola, and a pair that stays open: root of 0.5 - s^2 + 0.1 s = d0
    ((lambda s: 0.5 + 0.1 * s - s * s, lambda s: 2.0 - s),
     (0.1 + np.sqrt(0.01 + 4 * (0.5 - D0))) / 2),
])
def test_first_touch_lands_on_the_root_without_overlap(functions, root):
    eps = 1e-4
    crossing, close = D0 * (1 - 1e-9), D0 + 0.5 * eps
    path = _Gaps(*functions)
    steps = np.ones(3)
    contact = np.zeros(len(functions), bool)
    g_start = min(f(0.0) for f in functions)
    g_end = min(f(1.0) for f in functions)
    assert g_end < crossing
    lo = _first_touch(path, steps, contact, g_start, g_end, crossing, close)
    gap = min(f(lo) for f in functions)
    assert crossing <= gap < close
    assert lo == pytest.approx(root, abs=1e-4)
    # bisection to the window: log2(1 / width in s) halvings; fewer here
    assert path.calls < np.log2(1.0 / (0.5 * eps))


def test_solve_matrix_is_spsolve():
    if _cholmod() is None:
        pytest.skip("scikit-sparse (CHOLMOD) is not installed")
    params = cp.preset("paper", rows=3, cols=3, boundary="free")
    model = ArrayModel(params, np.ones(9), MechanicsOptions(sliding_dense_max=0))
    model.set_time(8.0)
    rest = model.two_r + model.d0
    # a chain 0-1-2 and 0-3 of contacts at the contact distance, slightly displaced
    u = 0.01 * np.random.default_rng(2).standard_normal((9, 2))
    ci, cj = np.array([1, 2, 3]), np.array([0, 1, 0])
    u[1] = u[0] + [rest - model.pitch, 0.0]
    u[2] = u[1] + [rest - model.pitch, 0.0]
    u[3] = u[0] + [0.0, rest - model.pitch]
    row = np.arange(9)
    projector = _Projector(model, row, 9, ci, cj)
    grad = np.random.default_rng(3).standard_normal((9, 2))
    *_, rows, cols, vals, rhs, _ = contact_least_squares(
        ci, cj, row, model.sites, u, 0.0, 0.0, rest, grad, 9, False)
    normal = projector.csc(vals)
    x = projector.solve_matrix(normal, rhs)
    reference = sp.linalg.spsolve(sp.csc_matrix((vals, (rows, cols)), shape=(3, 3)), rhs)
    np.testing.assert_allclose(x, reference, rtol=1e-12)
    # the same pattern, other values: the analysis is reused
    x2 = projector.solve_matrix(projector.csc(2.0 * vals), rhs)
    np.testing.assert_allclose(x2, 0.5 * reference, rtol=1e-12)
    # not positive definite: None (the caller falls back to SuperLU)
    assert projector.solve_matrix(projector.csc(-vals), rhs) is None
