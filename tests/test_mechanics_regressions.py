"""Regressions found by running the pipeline: seeds and states that exercise a guard.

Each test names the run it comes from and the rule of the relaxation that
it checks (docs/mechanics.md describes the method).
"""

import json
from pathlib import Path

import numpy as np
import pytest

import condperc as cp
from condperc.experiment._seeds import root_seed_sequence, run_seeds
from condperc.mechanics import MechanicsOptions, _relax
from condperc.mechanics._model import ArrayModel
from condperc.mechanics._relax import ContactLog, _part_bundles, relax


def test_localised_relaxation_with_every_bundle_fixed():
    # 6 x 6 rigid array, run 2 of seed 1: a localised relaxation whose region held
    # no free bundle raised IndexError (found by `condperc paper --size 6`).
    params = cp.preset("paper", contact_model="welded", rows=6, cols=6)
    seed = run_seeds(root_seed_sequence(1), 3)[2]
    run = cp.simulate_etch(params, rng=np.random.default_rng(seed))
    assert run.converged.all()
    # no two tips closer than the contact distance, within the 0.05 nm that the
    # model needs (docs/mechanics.md, "Guarantees")
    assert run.min_gap.min() >= params.contact_distance - 0.05e-9


def test_regions_already_at_equilibrium_do_not_stall_the_relaxation(monkeypatch):
    # A damped step whose chosen regions are all at equilibrium (here: always
    # three wires of the fixed ring) must not choose them again and again
    # until the iteration budget runs out: such a batch marks the relaxation
    # stalled, and the next damped step is taken on the whole array.
    chosen = []

    def quiet_region(model, dw, dmax):
        chosen.append(dmax)
        return np.array([0, 1, 2])  # corner of the rigid ring: nothing to relax

    monkeypatch.setattr(_relax, "_region", quiet_region)
    options = MechanicsOptions(max_iterations=400, iterations_per_wire=0)
    params = cp.preset("paper", contact_model="welded", rows=10, cols=10, t_max=7.0)
    run = cp.simulate_etch(params, rng=4, options=options)
    assert chosen, "no damped step chose a region"
    assert run.converged.all() and len(run.contacts) > 20  # p(7) ~ 0.4 (README)


STALLED_PARTS = Path(__file__).parent / "data" / "stalled_parts_1000x1000.npz"


@pytest.mark.parametrize("tag", ["t10_65", "t10_90"])
def test_newton_steps_below_the_energy_noise_are_taken(tag):
    # Two cut-out parts of the 1000 x 1000 etch (paper preset, rigid ring,
    # seed 1) that exhaust their 5000 iterations at t = 10.65 and 10.9
    # without the noise_step rule
    # (captured by resuming the etch from a checkpoint at step 196 and
    # saving each failing part: wires, frozen halo, displacements, bundles,
    # contacts, generator state).  Their residual sat at 1.6e-9 and 2.2e-7
    # (tolerance 1e-9): the Newton step (7e-9 g0 or less) gains less energy
    # than the rounding noise of the energy sum (~5e-12 on 0.31, terms
    # that nearly cancel), so the Armijo test would refuse every trial.  A
    # Newton step below MechanicsOptions.noise_step is therefore taken
    # without it; both reach the tolerance in a few iterations, at
    # residuals of ~1e-11.
    params = cp.preset("paper", contact_model="welded", rows=1000, cols=1000)
    s = np.random.default_rng(1).uniform(1.0 - params.length_spread, 1.0, params.n_wires)
    with np.load(STALLED_PARTS, allow_pickle=False) as z:
        case = {k[len(tag) + 1:]: z[k] for k in z.files if k.startswith(tag + "_")}
    model = ArrayModel(params, s)
    model.set_time(float(case["t"]))
    part = model.subset(case["wires"], case["frozen"], case["u"])
    u = case["u"].copy()
    log = ContactLog()
    for a, b in case["contacts"].tolist():
        log.add(a, b, 0.0)
    n_contacts = len(log)
    rng = np.random.default_rng()
    rng.bit_generator.state = json.loads(str(case["rng"]))
    info = relax(part, u, _part_bundles(part.fixed, case["label"]), part.t, log, rng,
                 float(case["tol"]), budget=int(case["budget"]))
    assert info.converged and info.residual < float(case["tol"])
    assert info.iterations < 50  # 2-3 measured; the Armijo test alone exhausts the budget
    assert len(log) >= n_contacts
    gaps = part.gaps(u)[0]
    assert gaps.min() >= part.d0 * (1.0 - 1e-9)  # no overlap (docs/mechanics.md)


MISSED_FORCE = Path(__file__).parent / "data" / "sliding_free48_t20.55.npz"


@pytest.mark.slow
def test_a_region_that_misses_the_largest_force_is_widened():
    # Run 1 of the free 48 x 48 ensemble (rng 1, sliding, paper preset): the
    # equilibrium at t = 20.55 as its etch checkpoint holds it.  At t = 20.6 the
    # whole array's Hessian is indefinite (a snap), and the damped step picks the
    # region of the wires it moves most; the largest force (2.7e5 k_ref g0) sits on
    # a stiff contact outside it, whose tips that step hardly moves.  Relaxing that
    # region leaves the largest force exactly as it was, so picking the same region
    # again goes round in circles (no equilibrium within 2,000 iterations; with the
    # default budget of 46,080 the etch ran for half an hour without one); the
    # next region must take the wires where the force is, and then the step
    # converges in a few hundred iterations (522 with OpenBLAS under CHOLMOD, as make
    # installs it; 345 with Debian's reference BLAS, which rounds its supernodal
    # factorisations differently; without the rule: none).  Without the damping bound
    # (sliding_bound_start = 0, the solver the state comes from): with the bound
    # the step converges in 15 iterations whether or not the rule acts, so the
    # rule would go untested.
    from condperc.mechanics._run import restore_state
    from condperc.mechanics._sliding import relax_sliding

    with np.load(MISSED_FORCE, allow_pickle=False) as z:
        state = {k: z[k] for k in z.files}  # the arrays of the etch's checkpoint
    params = cp.preset("paper", rows=48, cols=48, boundary="free", t_max=24)
    model = ArrayModel(params, state["length_factors"],
                       MechanicsOptions(sliding_bound_start=0.0))
    u = np.zeros_like(state["u"])
    bundles = _relax.Bundles(model.fixed, model.options)
    contacts = ContactLog()
    gen = np.random.default_rng()
    restore_state(state, model, u, bundles, contacts, gen)
    model.set_time(20.6)
    info = relax_sliding(model, u, bundles, 20.6, contacts, gen, params.relax_tolerance,
                         budget=2000)
    assert info.converged and info.iterations < 2000, info.iterations
    assert len(contacts) >= 4662


def test_sliding_newton_at_the_noise_floor_ends_the_relaxation():
    # Gold preset, 20 x 20, run 476 of `condperc paper --runs 500` (root seed
    # 1): at t = 11.65 a region of 105 wires sat where its least-squares
    # contact forces leave 2e-8 k_ref g0 (the rounding of k_c = 3.5e10 on
    # their lengths), above the tolerance of 1e-9, and Newton's steps of
    # 1e-8 g0 were noise: the relaxation iterated until its budget of 8000
    # ran out.  Four Newton steps in a row below noise_step end it now.
    params = cp.preset("gold", rows=20, cols=20, contact_model="sliding", t_max=12.0)
    seed = run_seeds(root_seed_sequence(1), 500)[476]
    run = cp.simulate_etch(params, rng=np.random.default_rng(seed))
    assert run.converged.all()
    # no overlap beyond the 1e-3 of D0 that the relaxation refuses (_OVERLAP_TOL)
    assert run.min_gap.min() >= params.contact_distance * (1 - 1e-3)


def test_only_the_noise_floor_can_end_a_relaxation_that_cannot_meet_its_tolerance():
    # The same rule on a small etch: with rounding_step and settle_step far
    # below anything Newton can reach and a force tolerance of 1e-18 (below
    # the rounding of the forces), the noise-floor exit is the only way out of
    # a relaxation; without it the first one runs to its budget and raises
    # ConvergenceError (at t = 2.75, force 1.8e-18).
    params = cp.preset("paper", rows=6, cols=6, t_max=7.0, contact_model="sliding",
                       relax_tolerance=1e-18)
    options = MechanicsOptions(rounding_step=1e-300, settle_step=0.0)
    run = cp.simulate_etch(params, rng=3, options=options)
    assert run.converged.all() and len(run.contacts) > 0
    # the residual recorded is the force left, not the tolerance
    with_contacts = np.array([run.contacts.count_at(t) for t in run.times]) > 0
    assert np.all(run.residual[with_contacts] > 0)
