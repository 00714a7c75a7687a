"""Tests of the etch-driven clumping (condperc.mechanics).

Reference values: the analytic pair snap-in length and lattice instability
length (docs/model.md, "Two analytic results the mechanics reproduces";
docs/references.md, "Forces and bending"; condperc.physics), the
lambda = C L^4 / (E I g0^3.5) invariance, and brute-force geometry
(scipy.spatial.distance) as the independent check of every snapshot.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from _geometry import all_gaps

import condperc as cp
from condperc import physics
from condperc.mechanics import MechanicsOptions

# one xdist worker runs this module (pytest --dist loadgroup), so each of its
# module-scoped runs (array_run) is computed once
pytestmark = pytest.mark.xdist_group("mechanics")

PAPER = cp.preset("paper", contact_model="welded")
#: Stated tolerance on gaps: no gap below the contact distance by more than
#: this, and every contact at the contact distance within it (metres).
#: It is MechanicsOptions.contact_eps (1e-4 wall gaps = 0.001 nm), far below the
#: 0.05 nm the model needs (docs/mechanics.md, "Guarantees").
GAP_TOL = MechanicsOptions().contact_eps * PAPER.wall_gap


def _pair(params: cp.Params, dt: float = 0.001) -> cp.Params:
    """Two free wires of equal length, v0 chosen so the analytic snap-in is at t = 1."""
    return params.replace(rows=1, cols=2, boundary="free", length_spread=0.0,
                          v0=params.pair_snap_in_length, t_max=1.05, dt=dt)


# -- analytic instabilities -------------------------------------------------

@pytest.mark.parametrize("material", [
    dict(),                                             # paper, as printed: L* = 213 nm
    dict(youngs_modulus=78e9, hamaker=1e-20),           # L* = 1196 nm (docs/model.md)
    dict(youngs_modulus=78e9, hamaker=2.5e-19),         # gold: L* = 535 nm (docs/model.md)
    dict(youngs_modulus=200e9, hamaker=1.5e-19, radius=30e-9, wall_gap=8e-9),  # Ni, own geometry
])
def test_pair_snaps_at_analytic_length(material):
    params = _pair(PAPER.replace(**material))
    run = cp.simulate_etch(params, rng=0, times=[1.05])
    assert len(run.contacts) == 1
    # analytic: L*^4 = 3 E I g_s^3.5 / (5 C), g_s = 5 g0 / 7 (docs/model.md); v0 = L*, so t_on = 1
    # up to the etch step 0.001; required within 1 %
    assert run.contacts.t_on[0] == pytest.approx(1.0, abs=1.5e-3)
    assert run.contacts.t_on[0] >= 1.0 - 1e-12  # never before the analytic instability


@pytest.mark.parametrize("material", [
    dict(),                                             # paper, as printed: L* = 213 nm
    dict(youngs_modulus=78e9, hamaker=2.5e-19),         # gold: L* = 535 nm (docs/model.md)
    dict(youngs_modulus=200e9, hamaker=1.5e-19, radius=30e-9, wall_gap=8e-9),  # Ni, own geometry
])
def test_pair_snap_timed_within_a_coarse_step(material):
    # dt = 0.05 alone would catch the snap at t = 1.05 (5 % late); bisecting the
    # step to 1e-6 finds the analytic L* (t = 1, as above) to that resolution
    params = _pair(PAPER.replace(**material), dt=0.05).replace(contact_time_resolution=1e-6)
    run = cp.simulate_etch(params, rng=0, times=[1.05])
    assert len(run.contacts) == 1
    assert 1.0 - 1e-12 <= run.contacts.t_on[0] <= 1.0 + 1e-6
    coarse = cp.simulate_etch(params.replace(contact_time_resolution=0.0), rng=0, times=[1.05])
    assert coarse.contacts.t_on[0] == pytest.approx(1.05, abs=1e-12)


def test_snap_timing_falls_back_to_the_step_when_probes_do_not_converge():
    # every bisection probe exhausts its budget (as just past a fold): each counts
    # as "snapped by then", and the snap stays at the converged state of the step
    options = MechanicsOptions(midpoint_iterations=1, iterations_per_wire=0)
    params = _pair(PAPER, dt=0.05).replace(contact_time_resolution=1e-6)
    run = cp.simulate_etch(params, rng=0, times=[1.05], options=options)
    assert len(run.contacts) == 1 and run.converged.all()
    assert run.contacts.t_on[0] == pytest.approx(1.05, abs=1e-12)
    gap = all_gaps(run, 1.05)[0, 1]
    assert abs(gap - params.contact_distance) <= GAP_TOL


def test_uniform_lattice_snap_timed_within_a_coarse_step():
    # L_lat = 1.13 L* (docs/model.md) at t = 1; the relaxation slows down critically
    # just past it, so the snap can be timed later than the fold by a little
    # more than the resolution (_run._advance): within 1e-3 of t = 1 here
    params = PAPER.replace(rows=6, cols=6, boundary="periodic", length_spread=0.0,
                           v0=PAPER.lattice_instability_length, t_max=1.1, dt=0.05,
                           contact_time_resolution=1e-4)
    run = cp.simulate_etch(params, rng=5, times=[1.1])
    assert 1.0 - 1e-9 <= run.contacts.t_on[0] <= 1.0 + 1e-3


def test_pair_reference_lengths_match_design():
    # docs/model.md: 213 nm (paper), 1196 nm (E = 78 GPa, A = 1e-20 J), 535 nm (A = 2.5e-19 J)
    assert PAPER.pair_snap_in_length == pytest.approx(213e-9, rel=3e-3)
    assert PAPER.replace(youngs_modulus=78e9).pair_snap_in_length == pytest.approx(
        1196e-9, rel=1e-3)
    assert PAPER.replace(youngs_modulus=78e9, hamaker=2.5e-19).pair_snap_in_length == (
        pytest.approx(535e-9, rel=1e-3))


def _uniform_hessian_min(params: cp.Params, t: float):
    """Lowest eigenpair of the Hessian of the undisplaced uniform periodic lattice."""
    from condperc.mechanics._kernels import assemble_hessian
    from condperc.mechanics._model import ArrayModel

    model = ArrayModel(params, np.ones(params.n_wires))
    model.set_time(t)
    u = np.zeros((model.n, 2))
    model.update_list(u, force=True)
    lab = np.arange(model.n)
    _, _, h_s = model.springs(u)
    _, _, h_p, _, _ = model.pairs(u, lab)
    rows, cols, vals = assemble_hessian(h_s, model.pi, model.pj, h_p)
    h = np.zeros((2 * model.n, 2 * model.n))
    np.add.at(h, (rows, cols), vals)
    w, v = np.linalg.eigh(h)
    return w, v


def test_uniform_lattice_loses_stability_at_analytic_length_in_column_pairing_mode():
    from scipy.optimize import brentq

    params = PAPER.replace(rows=8, cols=8, boundary="periodic", length_spread=0.0,
                           v0=PAPER.lattice_instability_length)
    # v0 = L_lat, so the analytic instability is at t = 1: L_lat = 1.13 L* (docs/model.md)
    t_c = brentq(lambda t: _uniform_hessian_min(params, t)[0][0], 0.8, 1.2, xtol=1e-6)
    assert t_c == pytest.approx(1.0, rel=0.02)
    assert PAPER.lattice_instability_length / PAPER.pair_snap_in_length == pytest.approx(
        1.13, abs=0.005)  # (7/5)^(7/8) / 2^(1/4) = 1.1326
    # the soft mode: neighbouring columns pair up, u_x = (-1)^col, uniform along columns
    w, v = _uniform_hessian_min(params, t_c)
    soft = v[:, np.abs(w - w[0]) < 1e-6 * np.abs(w).max()]
    col = np.arange(params.n_wires) % params.cols
    mode = np.zeros((params.n_wires, 2))
    mode[:, 0] = (-1.0) ** col
    mode = mode.ravel() / np.linalg.norm(mode)
    # the pairing mode lies in the soft eigenspace (norm of its projection is 1)
    assert np.linalg.norm(soft.T @ mode) == pytest.approx(1.0, abs=1e-6)


def test_uniform_periodic_array_first_contacts_just_after_instability():
    params = PAPER.replace(rows=6, cols=6, boundary="periodic", length_spread=0.0,
                           v0=PAPER.lattice_instability_length, t_max=1.1, dt=0.005)
    run = cp.simulate_etch(params, rng=5, times=[1.1])
    first = run.contacts.t_on[0]
    # analytic L_lat at t = 1 (v0 = L_lat); the snap is caught at the next etch step
    assert 1.0 - 1e-9 <= first <= 1.0 + 0.02
    # first contacts are nearest-neighbour pairs (centre distance one pitch at rest)
    i = run.contacts.i[run.contacts.t_on == first]
    j = run.contacts.j[run.contacts.t_on == first]
    ri, ci = np.divmod(i, 6)
    rj, cj = np.divmod(j, 6)
    d = np.minimum(np.abs(ri - rj), 6 - np.abs(ri - rj)) + np.minimum(
        np.abs(ci - cj), 6 - np.abs(ci - cj))
    assert np.all(d == 1)


def test_elastica_agrees_with_linear_for_small_loads():
    lin = cp.simulate_etch(_pair(PAPER), rng=0, times=[0.9, 1.05])
    ela = cp.simulate_etch(_pair(PAPER).replace(bending="elastica"), rng=0, times=[0.9, 1.05])
    assert ela.contacts.t_on[0] == pytest.approx(lin.contacts.t_on[0], abs=1e-9)
    # at t = 0.9 the tips are bent by ~1 nm of 190 nm: the elastica differs by O((u/L)^2)
    dl, de = lin.tip_positions(0.9), ela.tip_positions(0.9)
    disp = np.abs(lin.displacements[0]).max()
    assert disp > 0.5e-9
    assert np.abs(dl - de).max() < 1e-3 * disp
    # and the force law itself: alpha = F L^2 / EI -> 3 delta for small delta (Euler-Bernoulli)
    assert float(physics.elastica_load(1e-3)) == pytest.approx(3e-3, rel=1e-5)


# -- invariants of every snapshot ---------------------------------------------

@pytest.fixture(scope="module", params=["rigid", "free", "periodic", "rigid-parts",
                                        "periodic-parts", "rigid-timed"])
def array_run(request):
    """10 x 10 runs; "-parts": every snap relaxed on a cut-out model of its region,
    the method of arrays of 4096 wires and more (MechanicsOptions.extract_min);
    "-timed": each snap timed within its etch step to 1e-3 (contact_time_resolution)."""
    boundary, _, variant = request.param.partition("-")
    params = PAPER.replace(rows=10, cols=10, boundary=boundary,
                           contact_time_resolution=1e-3 if variant == "timed" else 0.0)
    options = MechanicsOptions(extract_min=0) if variant == "parts" else None
    return cp.simulate_etch(params, rng=11, options=options)


def test_snapshot_invariants(array_run):
    run = array_run
    p = run.params
    assert len(run.contacts) > 10  # the array clumps by t = 13 (paper preset)
    for k, t in enumerate(run.times):
        assert run.converged[k]
        # force residual below the tolerance (relative to 3 E I g0 / L_max^3)
        lmax = p.v0 * t * run.length_factors.max()
        unit = physics.cantilever_stiffness(lmax, p.radius, p.youngs_modulus) * p.wall_gap
        assert run.residual[k] <= p.relax_tolerance * unit
        gaps = all_gaps(run, t)
        # no two tips closer than the contact distance (minus the stated tolerance)
        assert gaps.min() >= p.contact_distance - GAP_TOL
        assert run.min_gap[k] == pytest.approx(gaps.min(), abs=1e-15)
        # every contact present sits at the contact distance
        e = run.edges(t)
        if len(e):
            assert np.abs(gaps[e[:, 0], e[:, 1]] - p.contact_distance).max() <= GAP_TOL
        # rigid boundary wires exactly at their sites
        if run.boundary == "rigid":
            r, c = np.divmod(np.arange(run.n_wires), run.cols)
            ring = (r == 0) | (c == 0) | (r == run.rows - 1) | (c == run.cols - 1)
            assert np.all(run.displacements[k][ring] == 0.0)
            assert np.array_equal(run.tip_positions(t)[ring], run.sites[ring])


def test_contacts_sorted_and_consistent(array_run):
    c = array_run.contacts
    assert np.all(np.diff(c.t_on) >= 0)
    assert np.all(c.i < c.j)
    assert len({(a, b) for a, b in zip(c.i, c.j, strict=True)}) == len(c)  # no duplicates
    on_grid = np.isclose(np.round(c.t_on / 0.05) * 0.05, c.t_on, rtol=0, atol=1e-12)
    if array_run.params.contact_time_resolution == 0:
        # contact times are etch steps (multiples of dt = 0.05)
        assert np.all(on_grid)
    else:  # snaps are timed between the steps
        assert not np.all(on_grid)
        assert c.t_on.min() > 0 and c.t_on.max() <= array_run.times[-1]


def test_exposed_lengths_and_length_factors(array_run):
    run = array_run
    s = run.length_factors
    assert np.all((s >= 1 - run.params.length_spread) & (s <= 1))
    np.testing.assert_array_equal(run.exposed_lengths(3.0), run.params.v0 * 3.0 * s)


def test_graph_carries_positions(array_run):
    run = array_run
    g = run.graph(13)
    assert g.number_of_nodes() == run.n_wires
    assert g.number_of_edges() == run.contacts.count_at(13)
    k = 2 * run.cols + 3
    assert g.nodes[k]["row"] == 2 and g.nodes[k]["col"] == 3
    np.testing.assert_allclose(g.nodes[k]["pos"], run.tip_positions(13)[k])
    assert g.nodes[k]["site"] == pytest.approx((3 * run.params.pitch, 2 * run.params.pitch))


def test_tip_positions_needs_a_snapshot_time(array_run):
    with pytest.raises(cp.CondpercError, match="snapshot time"):
        array_run.tip_positions(2.5)


# -- reproducibility and invariance ----------------------------------------

def test_same_seed_same_history_different_seed_different():
    params = PAPER.replace(rows=8, cols=8)
    a = cp.simulate_etch(params, rng=4)
    b = cp.simulate_etch(params, rng=np.random.default_rng(4))
    c = cp.simulate_etch(params, rng=5)
    for name in ("i", "j", "t_on"):
        np.testing.assert_array_equal(getattr(a.contacts, name), getattr(b.contacts, name))
    np.testing.assert_array_equal(a.displacements, b.displacements)
    assert not np.array_equal(a.length_factors, c.length_factors)
    assert (len(a.contacts) != len(c.contacts) or not np.array_equal(a.contacts.i, c.contacts.i)
            or not np.array_equal(a.contacts.t_on, c.contacts.t_on))


def test_stiffer_wires_clump_later_by_lambda_scaling():
    # lambda = C L^4 / (E I g0^3.5): E x 16 is undone by L x 2, i.e. t x 2
    base = PAPER.replace(rows=8, cols=8, t_max=12.0, dt=0.1)
    stiff = base.replace(youngs_modulus=16 * base.youngs_modulus, t_max=24.0, dt=0.2)
    a = cp.simulate_etch(base, rng=2, times=np.arange(1.0, 13.0))
    b = cp.simulate_etch(stiff, rng=2, times=2 * np.arange(1.0, 13.0))
    assert len(a.contacts) > 5
    np.testing.assert_array_equal(a.contacts.i, b.contacts.i)
    np.testing.assert_array_equal(a.contacts.j, b.contacts.j)
    np.testing.assert_allclose(b.contacts.t_on, 2 * a.contacts.t_on, rtol=1e-12)
    np.testing.assert_allclose(b.displacements, a.displacements, atol=1e-15)


# -- files -----------------------------------------------------------------

def test_save_load_round_trip(tmp_path, array_run):
    path = tmp_path / "run.npz"
    array_run.save(path)
    back = cp.load_run(path)
    assert back.params == array_run.params
    assert (back.rows, back.cols, back.boundary) == (array_run.rows, array_run.cols,
                                                      array_run.boundary)
    for f in dataclasses.fields(array_run):
        a, b = getattr(array_run, f.name), getattr(back, f.name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b)
            assert a.dtype == b.dtype
    for name in ("i", "j", "t_on"):
        np.testing.assert_array_equal(getattr(back.contacts, name),
                                      getattr(array_run.contacts, name))
    assert [p.name for p in tmp_path.iterdir()] == ["run.npz"]  # no temporary left behind
    # readable without condperc, and without pickle
    with np.load(path, allow_pickle=False) as z:
        assert str(z["format"]) == "condperc.EtchRun"


def test_load_run_errors_name_the_file(tmp_path):
    missing = tmp_path / "nope.npz"
    with pytest.raises(cp.InputFileError, match=r"nope\.npz"):
        cp.load_run(missing)
    bad = tmp_path / "bad.npz"
    bad.write_text("not a zip")
    with pytest.raises(cp.InputFileError, match=r"bad\.npz"):
        cp.load_run(bad)
    other = tmp_path / "other.npz"
    np.savez(other, x=np.arange(3))
    with pytest.raises(cp.InputFileError, match=r"other\.npz"):
        cp.load_run(other)


# -- bad input and failure ---------------------------------------------------

def test_bad_input_is_one_clear_error():
    with pytest.raises(cp.ParameterError, match="params"):
        cp.simulate_etch({"rows": 3})
    with pytest.raises(cp.ParameterError, match="times"):
        cp.simulate_etch(PAPER.replace(rows=3, cols=3), times=[2.0, 1.0])
    with pytest.raises(cp.ParameterError, match="times"):
        cp.simulate_etch(PAPER.replace(rows=3, cols=3), times=[20.0])
    with pytest.raises(cp.ParameterError, match="periodic"):
        cp.simulate_etch(PAPER.replace(rows=2, cols=2, boundary="periodic"))
    with pytest.raises(cp.ParameterError, match="relax_tolerance"):
        PAPER.replace(relax_tolerance=0.0)


@pytest.mark.parametrize("model", ["welded", "sliding"])
def test_non_convergence_is_reported(model):
    # the options reach the relaxation of either contact model
    options = MechanicsOptions(max_iterations=1, iterations_per_wire=0)
    params = PAPER.replace(rows=4, cols=4, boundary="free", t_max=2.0, contact_model=model)
    with pytest.raises(RuntimeError, match="etch time") as failure:
        cp.simulate_etch(params, options=options)
    assert isinstance(failure.value, cp.ConvergenceError)


def test_options_are_checked():
    with pytest.raises(cp.ParameterError, match="options"):
        cp.simulate_etch(PAPER.replace(rows=3, cols=3), options={"sliding_trust": 0.1})
    with pytest.raises(cp.ParameterError, match="welded_trust"):
        MechanicsOptions(welded_trust=0.0)
    with pytest.raises(cp.ParameterError, match="local_max"):
        MechanicsOptions(local_max=1.5)
    with pytest.raises(cp.ParameterError, match="max_iterations"):
        MechanicsOptions(max_iterations=2.5)
    assert MechanicsOptions(max_iterations=np.int64(7)).max_iterations == 7
    with pytest.raises(dataclasses.FrozenInstanceError):
        MechanicsOptions().kick = 1.0  # frozen: change a field with replace
    assert repr(MechanicsOptions()) == "MechanicsOptions()"


def test_zipping_closes_a_two_by_two_bundle():
    # four free wires: two pairs meet at one contact; the fourth side then closes
    # (zipping) into a rhombus of side 2R + D0, or stays open with rigid bundles
    params = PAPER.replace(rows=2, cols=2, boundary="free", t_max=8.0)
    for seed in range(3):
        zipped = cp.simulate_etch(params, rng=seed)
        rigid = cp.simulate_etch(params.replace(zipping=False), rng=seed)
        assert len(zipped.contacts) == 4 and len(rigid.contacts) == 3
        gaps = all_gaps(zipped, 8.0)
        sides = gaps[[0, 0, 1, 2], [1, 2, 3, 3]]
        np.testing.assert_allclose(sides, PAPER.contact_distance, atol=1e-15)
        # a rhombus of side s = 2R + D0: its diagonals obey d1^2 + d2^2 = 4 s^2
        side = 2 * PAPER.radius + PAPER.contact_distance
        d1, d2 = gaps[[0, 1], [3, 2]] + 2 * PAPER.radius
        assert d1**2 + d2**2 == pytest.approx(4 * side**2, rel=1e-9)


def test_gold_preset_is_the_paper_preset_on_the_same_time_axis():
    # the gold preset matches v0 so that lambda(t) = C L^4 / (E I g0^3.5) equals the
    # paper's at every t (condperc._params._onset_matched_v0): the same clumping
    paper = cp.preset("paper", contact_model="welded", rows=8, cols=8, t_max=10.0)
    gold = cp.preset("gold", contact_model="welded", rows=8, cols=8, t_max=10.0)
    a, b = cp.simulate_etch(paper, rng=3), cp.simulate_etch(gold, rng=3)
    assert len(a.contacts) > 5
    np.testing.assert_array_equal(a.contacts.i, b.contacts.i)
    np.testing.assert_array_equal(a.contacts.j, b.contacts.j)
    np.testing.assert_allclose(a.contacts.t_on, b.contacts.t_on, rtol=1e-12)
