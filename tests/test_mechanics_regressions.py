"""Regressions found by running the pipeline: each one a seed that once failed."""

import numpy as np

import condperc as cp
from condperc.experiment._seeds import root_seed_sequence, run_seeds


def test_localised_relaxation_with_every_bundle_fixed():
    # 6 x 6 rigid array, run 2 of seed 1: a localised relaxation whose region held
    # no free bundle raised IndexError (found by `condperc paper --size 6`).
    params = cp.preset("paper", rows=6, cols=6)
    seed = run_seeds(root_seed_sequence(1), 3)[2]
    run = cp.simulate_etch(params, rng=np.random.default_rng(seed))
    assert run.converged.all()
    # no two tips closer than the contact distance (design.md; 0.05 nm tolerance, issue 3)
    assert run.min_gap.min() >= params.contact_distance - 0.05e-9


def test_regions_already_at_equilibrium_do_not_stall_the_relaxation(monkeypatch):
    # A damped step whose chosen regions are all at equilibrium (here: always
    # three wires of the fixed ring) used to be chosen again and again until
    # the iteration budget ran out.  Now such a batch marks the relaxation
    # stalled and the next damped step is taken on the whole array.
    import numpy as np

    from condperc.mechanics import _relax

    chosen = []

    def quiet_region(model, dw, dmax):
        chosen.append(dmax)
        return np.array([0, 1, 2])  # corner of the rigid ring: nothing to relax

    monkeypatch.setattr(_relax, "_region", quiet_region)
    monkeypatch.setattr(_relax, "MAX_ITERATIONS", 400)
    monkeypatch.setattr(_relax, "ITERATIONS_PER_WIRE", 0)
    params = cp.preset("paper", rows=10, cols=10, t_max=7.0)
    run = cp.simulate_etch(params, rng=4)
    assert chosen, "no damped step chose a region"
    assert run.converged.all() and len(run.contacts) > 20  # p(7) ~ 0.4 (README)
