"""The projection of the sliding model's trial points back onto their contacts.

``_Projector`` does Gauss-Newton on the contacts' centre distances.  The
references are geometry that can be worked out by hand: one contact
between two free tips is corrected by moving each tip half the mismatch
along the line of centres (the minimum-norm move), a rhombus of four
touching tips with its short diagonal (two equilateral triangles) is a
consistent set that the projection must reach to rounding, and a tip held
between two tips further apart than two contact distances cannot touch
both, so there the projection must stop without running away.
"""

from __future__ import annotations

import numpy as np
import pytest

import condperc as cp
from condperc.mechanics import MechanicsOptions
from condperc.mechanics._kernels import contact_mismatch
from condperc.mechanics._model import ArrayModel
from condperc.mechanics._sliding import _Projector


def _model(rows, cols, **options):
    params = cp.preset("paper", rows=rows, cols=cols, boundary="free", t_max=1.0)
    model = ArrayModel(params, np.ones(rows * cols), MechanicsOptions(**options))
    model.set_time(1.0)
    return model


def _projector(model, ci, cj):
    row = np.arange(model.n)  # every tip may move
    return _Projector(model, row, model.n, np.asarray(ci), np.asarray(cj))


def _mismatch(model, u, ci, cj, length):
    return contact_mismatch(np.asarray(ci), np.asarray(cj), model.sites, u, 0.0, 0.0, length)


def test_one_contact_moves_both_tips_half_the_mismatch():
    model = _model(1, 2)
    rest = model.two_r + model.d0
    u = np.zeros((2, 2))
    u[0, 0] = 0.5 * (model.pitch - rest) - 0.01  # tips 0.02 g0 further apart than rest
    u[1, 0] = -0.5 * (model.pitch - rest) + 0.01
    start = u.copy()
    _projector(model, [0], [1])(u, np.array([rest]))
    # the minimum-norm correction of one distance: each tip 0.01 g0 along the line
    np.testing.assert_allclose(u - start, [[0.01, 0.0], [-0.01, 0.0]], atol=1e-12)
    assert _mismatch(model, u, [0], [1], np.array([rest]))[2] <= 1e-11


@pytest.mark.parametrize("newton", [6, 0])
def test_rhombus_reaches_its_lengths(newton):
    # a 2 x 2 bundle sheared into two equilateral triangles: sides and the
    # short diagonal at the contact distance (five contacts, all consistent)
    model = _model(2, 2, project_newton=newton, project_sweeps=200)
    rest = model.two_r + model.d0
    corners = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, np.sqrt(3) / 2], [1.5, np.sqrt(3) / 2]])
    rng = np.random.default_rng(7)
    u = corners * rest - model.sites + rng.normal(0.0, 2e-3, (4, 2))
    ci, cj = [0, 0, 1, 1, 2], [1, 2, 2, 3, 3]
    length = np.full(5, rest)
    assert _mismatch(model, u, ci, cj, length)[2] > 1e-3
    start = u.copy()
    _projector(model, ci, cj)(u, length)
    assert _mismatch(model, u, ci, cj, length)[2] <= model.options.project_tol
    assert np.abs(u - start).max() < 1e-2  # a correction of the 2e-3 perturbation


def test_gauss_newton_converges_where_few_sweeps_do_not():
    # the same rhombus: six Gauss-Newton iterations reach 1e-11 g0, where
    # three Gauss-Seidel sweeps alone leave the contacts off their lengths
    rest_of = {}
    for newton, sweeps in ((6, 0), (0, 3)):
        model = _model(2, 2, project_newton=newton, project_sweeps=sweeps)
        rest = model.two_r + model.d0
        corners = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, np.sqrt(3) / 2],
                            [1.5, np.sqrt(3) / 2]])
        u = corners * rest - model.sites + np.random.default_rng(8).normal(0.0, 5e-2, (4, 2))
        ci, cj = [0, 0, 1, 1, 2], [1, 2, 2, 3, 3]
        _projector(model, ci, cj)(u, np.full(5, rest))
        rest_of[newton] = _mismatch(model, u, ci, cj, np.full(5, rest))[2]
    assert rest_of[6] <= 1e-11
    assert rest_of[0] > 1e-6


def test_impossible_contacts_do_not_run_away():
    # a free tip between two held tips 2 pitches apart cannot touch both
    # (2 pitches > 2 contact distances); Gauss-Newton on the two nearly
    # parallel distances moves it 1.7 g0 sideways and raises the mismatch
    # from 0.98 to 1.27 g0: the iteration is undone instead
    model = _model(1, 3, project_newton=50, project_sweeps=0)
    rest = model.two_r + model.d0
    u = np.zeros((3, 2))
    u[1, 1] = 1e-3
    row = np.array([-1, 0, -1])
    ci, cj, length = np.array([0, 1]), np.array([1, 2]), np.full(2, rest)
    before = _mismatch(model, u, ci, cj, length)[2]
    assert before == pytest.approx(model.pitch - rest, rel=1e-6)  # 1e-3 g0 off the line
    start = u.copy()
    _Projector(model, row, 1, ci, cj)(u, length)
    assert _mismatch(model, u, ci, cj, length)[2] <= before
    assert np.abs(u - start).max() < 1e-2
