"""The clumping statistics must not depend on the numerical method's knobs.

Halving the etch step, halving the trust radius of the relaxation and
tightening the force tolerance 100-fold, relaxing each snap on a model
of its region alone (the method of large arrays), or timing each snap
within the etch step (``contact_time_resolution``), must leave the contact
fraction p(t) and the mean bundle size unchanged within statistical error,
in both contact models.  The
comparison is paired (same seeds, so the same wire lengths); the
tolerance is three standard errors of the paired differences, plus 0.01
for the few seeds where the cascades at the onset differ at all.
"""

from __future__ import annotations

import functools

import networkx as nx
import numpy as np
import pytest

import condperc as cp
from condperc.mechanics import MechanicsOptions

# one xdist worker runs this module (pytest --dist loadgroup), so its
# module-scoped results are computed once
pytestmark = pytest.mark.xdist_group("mechanics-invariance")

#: Paired seeds per model: the sliding model's cascades vary more from seed to
#: seed (its standard errors of S at t = 8 are twice the welded model's).  The
#: tolerance, 3 standard errors of the mean paired difference, scales with the
#: sample: for a method that changes nothing, |mean| > 3 SE has a chance of
#: 2.0 % per column with 8 seeds (Student's t, 7 degrees of freedom; 3.0 % with
#: 6), before the 0.01 added.  Measured with 8 sliding seeds: the worst column
#: of each test at 0.28-0.48 of its tolerance (with 12 seeds: 0.27-0.38;
#: welded, 6 seeds: 0-0.44).
SEEDS = {"welded": range(6), "sliding": range(8)}
TIMES = (5.0, 6.0, 7.0, 8.0)
BASE = cp.preset("paper", rows=10, cols=10, t_max=8.0)


def _stats(params, trust=None, parts=False, options=None):
    """p and S at each of TIMES, one row per seed.

    ``trust``: the trust radius of the contact model times this;
    ``parts``: every snap relaxed on a model of its region alone;
    ``options``: the solver's options (default: the defaults).
    """
    options = options or MechanicsOptions()
    if trust is not None:
        name = f"{params.contact_model}_trust"
        options = options.replace(**{name: trust * getattr(options, name)})
    if parts:
        options = options.replace(extract_min=0, adjacency_min=0)
    bonds = 2 * BASE.rows * (BASE.cols - 1)
    out = []
    for seed in SEEDS[params.contact_model]:
        run = cp.simulate_etch(params, rng=seed, times=TIMES, options=options)
        row = []
        for t in TIMES:
            sizes = [len(c) for c in nx.connected_components(run.graph(t))]
            row += [run.contacts.count_at(t) / bonds, float(np.mean(sizes))]
        out.append(row)
    return np.array(out)


@functools.cache
def _reference(model):
    params = BASE.replace(contact_model=model)
    return params, _stats(params)


@pytest.fixture(scope="module", params=["sliding", "welded"])
def reference(request):
    return _reference(request.param)


def _assert_same(a, b):
    diff = b - a
    se = diff.std(axis=0, ddof=1) / np.sqrt(diff.shape[0])
    assert np.all(np.abs(diff.mean(axis=0)) <= 3 * se + 0.01), (a.mean(0), b.mean(0))
    # the clumping is under way: p(8) is well above zero (paper preset, 10 x 10)
    assert a[:, -2].mean() > 0.3


@pytest.mark.slow
def test_half_the_etch_step(reference):
    params, stats = reference
    _assert_same(stats, _stats(params.replace(dt=params.dt / 2)))


@pytest.mark.slow
def test_half_the_trust_radius(reference):
    params, stats = reference
    # every column, the sliding model's onset cascade at t = 5 included (most
    # wires pair up within one etch step there, the column most sensitive to
    # the path of the damped flow)
    _assert_same(stats, _stats(params, trust=0.5))


@pytest.mark.slow
def test_tighter_force_tolerance(reference):
    params, stats = reference
    _assert_same(stats, _stats(params.replace(relax_tolerance=params.relax_tolerance / 100)))


@pytest.mark.slow
def test_snaps_relaxed_on_cut_out_regions():
    # the welded model's method for large arrays (the sliding model localises in place)
    params = BASE.replace(contact_model="welded")
    _assert_same(_stats(params), _stats(params, parts=True))


@pytest.mark.slow
@pytest.mark.parametrize("pivots", [True, False])
def test_sliding_snaps_relaxed_in_regions_first(pivots):
    # the sliding model's method for large arrays (at least local_min wires):
    # a snap relaxed on its region of the array, the rest held, before the
    # whole array; the region of the factorisation's non-positive pivots, or
    # of a damped step of the whole array
    params, stats = _reference("sliding")
    regions = MechanicsOptions(local_min=0, pivot_regions=pivots)
    _assert_same(stats, _stats(params, options=regions))


@pytest.mark.slow
def test_snaps_timed_within_the_etch_step(reference):
    # each snap taken at its own time (bisection to 1e-3) instead of the next step
    params, stats = reference
    _assert_same(stats, _stats(params.replace(contact_time_resolution=1e-3)))


@pytest.mark.slow
def test_newton_stopped_at_rounding_only():
    # settle_step 0: every relaxation runs Newton down to rounding_step
    # (1e-9 g0) instead of stopping after a step below 1e-5 g0 that leaves
    # the force within the tolerance
    params, stats = _reference("sliding")
    _assert_same(stats, _stats(params, options=MechanicsOptions(settle_step=0.0)))
