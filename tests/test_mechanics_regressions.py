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
