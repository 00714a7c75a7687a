"""Tests of resistor networks and the Kirchhoff backend.

Reference values are exact circuit results (series, parallel, Wheatstone
bridge, the full lattice of docs/references.md) or an independent dense
solve (pseudo-inverse of the Laplacian).
"""

from __future__ import annotations

import dataclasses
import importlib.util

import networkx as nx
import numpy as np
import pytest

import condperc
from condperc import ContactHistory, Contacts
from condperc.circuit import (
    ResistorNetwork,
    build_network,
    conductance_history,
    contact_resistances,
    solve,
)
from condperc.circuit._bonds import lattice_bonds, uniform_bond_history
from condperc.circuit._reduce import current_block, merge_parallel, series_parallel

METHODS = ["auto", "splu", "amg"] + [m for m, module in (("cholmod", "sksparse"),
                                                          ("qdldl", "qdldl"))
                                     if importlib.util.find_spec(module)]


def dense_conductance(n, edges, g, s, k):
    """Independent reference: effective conductance from the Laplacian pseudo-inverse."""
    lap = np.zeros((n, n))
    for (a, b), x in zip(edges, g, strict=True):
        lap[a, a] += x
        lap[b, b] += x
        lap[a, b] -= x
        lap[b, a] -= x
    graph = nx.Graph()
    graph.add_nodes_from(range(n))
    graph.add_edges_from(map(tuple, edges))
    if not nx.has_path(graph, s, k):
        return 0.0
    comp = sorted(nx.node_connected_component(graph, s))
    sub = lap[np.ix_(comp, comp)]
    pinv = np.linalg.pinv(sub)
    i, j = comp.index(s), comp.index(k)
    return 1.0 / (pinv[i, i] + pinv[j, j] - 2 * pinv[i, j])


def full_history(rows, cols, t_on=0.0):
    b = lattice_bonds(rows, cols)
    return ContactHistory(rows, cols, Contacts(b[:, 0], b[:, 1], np.full(len(b), t_on)))


# -- hand-solvable circuits -------------------------------------------------

@pytest.mark.parametrize("method", METHODS)
def test_series_and_parallel(method):
    # 1 S + 2 S in series = 2/3 S; in parallel with 1 S: 5/3 S (exact)
    net = ResistorNetwork.from_edges([(0, 1), (1, 2), (0, 2)], [1.0, 2.0, 1.0], 0, 2)
    sol = solve(net, method=method, bias_voltage=1.0)
    assert sol.conductance == pytest.approx(5 / 3, rel=1e-14)
    # node 1 divides the bias as 1/R1 : 1/R2 -> phi_1 = V * g1/(g1+g2) = 1/3 (exact)
    assert sol.potentials[1] == pytest.approx(1 / 3, rel=1e-14)


@pytest.mark.parametrize("method", METHODS)
def test_wheatstone_bridge(method):
    # R01=1, R02=2, R13=3, R23=4, bridge R12=5 (ohm).  Nodal analysis by hand:
    # with phi0=1, phi3=0:  node 1: (1-p1)/1 = p1/3 + (p1-p2)/5  -> 23 p1 - 3 p2 = 15
    #                       node 2: (1-p2)/2 = p2/4 + (p2-p1)/5  -> 19 p2 - 4 p1 = 10
    # -> p1 = 63/85, p2 = 58/85, I = (1-p1) + (1-p2)/2 = 71/170 A
    edges = [(0, 1), (0, 2), (1, 3), (2, 3), (1, 2)]
    g = 1 / np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    sol = solve(ResistorNetwork.from_edges(edges, g, 0, 3), method=method, bias_voltage=1.0)
    assert sol.conductance == pytest.approx(71 / 170, rel=1e-13)
    assert sol.potentials[1:3] == pytest.approx([63 / 85, 58 / 85], rel=1e-13)
    # balanced bridge (R01/R13 = R02/R23): no current in the bridge (exact)
    bal = solve(ResistorNetwork.from_edges(edges, 1 / np.array([1, 2, 3, 6, 5.0]), 0, 3))
    assert abs(bal.currents[4]) < 1e-15
    assert bal.conductance == pytest.approx(1 / 4 + 1 / 8, rel=1e-14)


@pytest.mark.parametrize(("rows", "cols"), [(3, 4), (20, 20), (37, 61)])
def test_full_lattice_with_bus_bars(rows, cols):
    # docs/references.md: full rows x cols lattice of equal g, bus bars on the
    # first and last columns: G = g rows / (cols - 1)
    params = condperc.preset("paper", rows=rows, cols=cols, electrode_resistance=0.0)
    sol = solve(build_network(full_history(rows, cols), 0.0, params))
    g = 1 / params.contact_resistance
    assert sol.conductance == pytest.approx(g * rows / (cols - 1), rel=1e-11)


@pytest.mark.parametrize("model", ["fixed", "lognormal"])
def test_spectral_pcg_on_complete_lattices(model):
    # the fast-transform preconditioner is the exact inverse for equal
    # conductances (one iteration); with a log-normal spread it needs more
    # iterations.  Reference: G = g rows/(cols-1) (references.md), or SuperLU.
    rows, cols = 30, 50
    params = condperc.preset("paper", rows=rows, cols=cols, electrode_resistance=0.0,
                             contact_resistance_model=model, contact_resistance_sigma=0.3)
    net = build_network(full_history(rows, cols), 0.0, params, rng=1)
    sol = solve(net, method="spectral")
    assert sol.method == "spectral-pcg"
    ref = (rows / (cols - 1) / params.contact_resistance if model == "fixed"
           else solve(net, method="splu").conductance)
    assert sol.conductance == pytest.approx(ref, rel=1e-11)


def test_full_lattice_with_electrode_resistance():
    # no vertical current by symmetry: each row is R_e + (cols-1) R_c + R_e in series,
    # rows in parallel: G = rows / ((cols-1) R_c + 2 R_e)
    rows, cols = 10, 10
    params = condperc.preset("paper", rows=rows, cols=cols)
    sol = solve(build_network(full_history(rows, cols), 0.0, params), bias_voltage=0.1)
    expected = rows / ((cols - 1) * params.contact_resistance + 2 * params.electrode_resistance)
    assert sol.conductance == pytest.approx(expected, rel=1e-12)
    assert sol.current == pytest.approx(0.1 * expected, rel=1e-12)


def test_no_path_gives_exact_zero():
    net = ResistorNetwork.from_edges([(0, 1), (2, 3), (4, 5)], 1.0, 0, 3, n_nodes=6)
    sol = solve(net, bias_voltage=1.0)
    assert sol.conductance == 0.0
    assert sol.current == 0.0
    assert sol.method == "no path"
    # the source's component sits at the bias, the sink's at 0, islands undefined
    assert sol.potentials[:4].tolist() == [1.0, 1.0, 0.0, 0.0]
    assert np.isnan(sol.potentials[4:]).all()


@pytest.mark.parametrize("seed", range(6))
def test_random_networks_with_islands_match_dense_reference(seed):
    rng = np.random.default_rng(seed)
    n = 60
    edges = rng.integers(0, n, (110, 2))
    edges = edges[edges[:, 0] != edges[:, 1]]
    g = rng.lognormal(0.0, 1.5, len(edges))
    net = ResistorNetwork.from_edges(edges, g, 0, 1, n_nodes=n)
    ref = dense_conductance(n, edges, g, 0, 1)
    for method in METHODS:
        sol = solve(net, method=method)
        assert sol.conductance == pytest.approx(ref, rel=1e-9, abs=0)
        assert sol.kcl_residual <= 1e-9 * max(np.abs(sol.currents).max(), 1e-300)


def test_dead_ends_and_hanging_loops_carry_no_current():
    # path 0-1-2 between the electrodes, a dead-end tree at 1 (3, 4) and a
    # triangle hanging from 2 (5, 6, 7): the hanging parts take the potential
    # of their attachment node and carry exactly no current
    edges = [(0, 1), (1, 2), (1, 3), (3, 4), (2, 5), (5, 6), (6, 7), (7, 5)]
    sol = solve(ResistorNetwork.from_edges(edges, 1.0, 0, 2), bias_voltage=1.0)
    assert sol.conductance == 0.5  # two unit resistors in series (exact)
    assert sol.potentials[[3, 4]].tolist() == [0.5, 0.5]
    assert sol.potentials[[5, 6, 7]].tolist() == [0.0, 0.0, 0.0]
    assert np.all(sol.currents[2:] == 0.0)


def test_current_block_matches_networkx_biconnected_components():
    # reference: networkx's biconnected components of the graph plus edge s-k
    rng = np.random.default_rng(3)
    hist = uniform_bond_history(15, 15, rng=rng)
    net = build_network(hist, 0.6, condperc.preset("paper", rows=15, cols=15))
    u, v, _ = merge_parallel(net.n_nodes, net.edges[:, 0], net.edges[:, 1], net.conductance)
    graph = nx.Graph(list(zip(u.tolist(), v.tolist(), strict=True)))
    s, k = net.source, net.sink
    assert nx.has_path(graph, s, k)
    comp = nx.node_connected_component(graph, s)
    keep = np.array([a in comp for a in u])
    mask = current_block(net.n_nodes, u[keep], v[keep], s, k)
    graph.add_edge(s, k)
    block = next(c for c in nx.biconnected_component_edges(graph)
                 if (s, k) in c or (k, s) in c)
    block = {tuple(sorted(e)) for e in block} - {tuple(sorted((s, k)))}
    got = {(int(a), int(b)) for a, b in zip(u[keep][mask], v[keep][mask], strict=True)}
    assert got == block


def _reduce(n, edges, g, terminals=(0, 1)):
    e = np.array(edges)
    return series_parallel(n, *merge_parallel(n, e[:, 0], e[:, 1], np.asarray(g)), terminals)


def test_series_parallel_reduces_a_series_parallel_network_to_one_resistor():
    # (0-2-3-1 with a doubled 2-3) in parallel with (0-4-1 with a doubled 4-1):
    # series-parallel between 0 and 1, so it reduces to one resistor whose
    # conductance is the exact one (dense reference)
    edges = [(0, 2), (2, 3), (3, 1), (2, 3), (0, 4), (4, 1), (4, 1)]
    g = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    u, v, gr, _ = _reduce(5, edges, g)
    assert (u.tolist(), v.tolist()) == ([0], [1])
    assert gr[0] == pytest.approx(dense_conductance(5, edges, g, 0, 1), rel=1e-14)


def test_series_parallel_leaves_a_bridge_alone():
    # the Wheatstone bridge is the smallest network that is not series-parallel
    edges = [(0, 2), (0, 3), (2, 1), (3, 1), (2, 3)]
    u, _, _, steps = _reduce(4, edges, [1.0] * 5)
    assert u.size == 5 and steps[0].size == 0


# -- building networks from histories ----------------------------------------

def test_build_network_nodes_and_electrodes():
    hist = full_history(3, 4)
    params = condperc.preset("paper", rows=3, cols=4)
    net = build_network(hist, 0.0, params)
    assert (net.n_nodes, net.source, net.sink) == (14, 12, 13)
    # 17 lattice bonds + 3 + 3 electrode resistors
    assert net.n_resistors == 17 + 6
    el = net.edges[-6:]
    assert el[:3, 1].tolist() == [12] * 3 and sorted(el[:3, 0].tolist()) == [0, 4, 8]
    assert el[3:, 1].tolist() == [13] * 3 and sorted(el[3:, 0].tolist()) == [3, 7, 11]
    assert net.wire[7].tolist() == [1, 3]
    assert net.wire[12].tolist() == [-1, -1]


def test_zero_electrode_resistance_merges_edge_columns():
    params = condperc.preset("paper", rows=3, cols=4, electrode_resistance=0.0)
    net = build_network(full_history(3, 4), 0.0, params)
    assert net.node_of_wire[[0, 4, 8]].tolist() == [12] * 3
    assert net.node_of_wire[[3, 7, 11]].tolist() == [13] * 3
    # vertical bonds inside a merged column vanish: 17 - 2*2 = 13 resistors
    assert net.n_resistors == 13
    sol = solve(net, bias_voltage=1.0)
    phi = net.wire_potentials(sol.potentials)
    # linear potential along the rows: 1, 2/3, 1/3, 0 (exact, by symmetry)
    assert phi.reshape(3, 4)[0] == pytest.approx([1, 2 / 3, 1 / 3, 0], rel=1e-13)


def test_periodic_history_is_refused():
    hist = ContactHistory(4, 4, boundary="periodic")
    with pytest.raises(condperc.CondpercError, match="periodic"):
        build_network(hist, 1.0)


def test_params_default_to_the_history_params():
    @dataclasses.dataclass(frozen=True)
    class Run(ContactHistory):
        params: condperc.Params | None = None

    p = condperc.preset("paper", rows=2, cols=3, contact_resistance=50.0,
                        electrode_resistance=0.0)
    hist = Run(2, 3, Contacts([0, 1], [1, 2], [0.0, 0.0]), params=p)
    # one row of two 50-ohm contacts between the bus bars: G = 1/100 S (series)
    assert solve(build_network(hist, 0.0)).conductance == pytest.approx(0.01, rel=1e-14)


def test_wire_resistance_in_series_with_the_electrodes():
    @dataclasses.dataclass(frozen=True)
    class Run(ContactHistory):
        params: condperc.Params | None = None

        def exposed_lengths(self, t):
            return np.full(self.n_wires, 100e-9 * t)

    p = condperc.preset("paper", rows=1, cols=2, wire_resistance=True, size_effect="none")
    hist = Run(1, 2, Contacts([0], [1], [0.0]), params=p)
    net = build_network(hist, 2.0)
    # R = 2 (R_e + rho L / (pi R^2)) + R_c with L = 200 nm (model in build_network)
    r_wire = p.wire_resistivity * 200e-9 / (np.pi * p.radius**2)
    expected = 1 / (2 * (p.electrode_resistance + r_wire) + p.contact_resistance)
    assert solve(net).conductance == pytest.approx(expected, rel=1e-13)


def test_contact_resistance_models():
    hist = uniform_bond_history(30, 30, rng=1)
    p = condperc.preset("paper", contact_resistance_model="lognormal",
                        contact_resistance_sigma=0.5)
    r = contact_resistances(hist, p, rng=2)
    # the median of a log-normal is contact_resistance, sigma of ln R is 0.5
    assert np.median(r) == pytest.approx(p.contact_resistance, rel=0.05)
    assert np.log(r).std() == pytest.approx(0.5, rel=0.05)
    assert np.array_equal(r, contact_resistances(hist, p, rng=2))  # seeded
    p2 = condperc.preset("paper", contact_resistance_model="two_population",
                         poor_contact_fraction=0.2)
    r2 = contact_resistances(hist, p2, rng=3)
    assert set(np.unique(r2)) == {p2.contact_resistance, p2.poor_contact_resistance}
    # binomial: fraction of poor contacts within 4 sigma of 0.2 (n = 1740)
    assert abs(np.mean(r2 == p2.poor_contact_resistance) - 0.2) < 4 * np.sqrt(0.16 / 1740)


# -- G(t) ---------------------------------------------------------------------

@pytest.mark.parametrize("model", ["fixed", "lognormal", "two_population"])
def test_rayleigh_monotonicity_of_g_t(model):
    # adding a conductance never lowers the effective conductance (Rayleigh)
    hist = uniform_bond_history(25, 25, rng=4, t_scale=13.0)
    p = condperc.preset("paper", rows=25, cols=25, contact_resistance_model=model)
    times = np.linspace(0, 13, 40)
    g = conductance_history(hist, times=times, params=p, rng=5).conductance
    assert g[0] == 0.0 and g[-1] > 0
    assert np.all(np.diff(g) >= -1e-12 * g.max())


def test_conductance_history_equals_one_solve_per_time():
    hist = uniform_bond_history(12, 12, rng=6, t_scale=13.0)
    p = condperc.preset("paper", rows=12, cols=12, contact_resistance_model="lognormal")
    times = np.array([2.0, 7.0, 7.0, 9.5, 13.0])
    g = conductance_history(hist, times=times, params=p, rng=8).conductance
    r = contact_resistances(hist, p, rng=8)
    ref = [solve(build_network(hist, t, p, resistances=r)).conductance for t in times]
    assert g == pytest.approx(ref, rel=1e-12)


def test_bad_networks_are_refused():
    with pytest.raises(condperc.CondpercError, match="conductance"):
        ResistorNetwork.from_edges([(0, 1)], [-1.0], 0, 1)
    with pytest.raises(condperc.CondpercError, match="itself"):
        ResistorNetwork.from_edges([(0, 0)], [1.0], 0, 1, n_nodes=2)
    with pytest.raises(condperc.CondpercError, match="source and sink"):
        ResistorNetwork.from_edges([(0, 1)], [1.0], 1, 1)
    net = ResistorNetwork.from_edges([(0, 1)], [1.0], 0, 1)
    with pytest.raises(condperc.CondpercError, match="backend"):
        solve(net, backend="spectre")
    with pytest.raises(condperc.CondpercError, match="bias"):
        solve(net, bias_voltage=0.0)


# -- conductance exponent -----------------------------------------------------

def test_conductance_exponent_is_near_grassberger():
    from condperc.circuit import conductance_exponent

    res = conductance_exponent([8, 16, 32, 48], 100, rng=11)
    # Grassberger 1999: t/nu = 0.9826(8).  Sizes this small carry finite-size
    # corrections of a few percent, so the check is 0.9826 within 3 sigma of
    # the fit plus 0.05 (a slope of 0 or 2 would fail)
    assert abs(res.t_over_nu - 0.9826) < 3 * res.t_over_nu_err + 0.05
    assert res.t_over_nu_err < 0.06
    # self-duality: half the L x (L+1) samples span at p = 1/2; binomial 4 sigma
    assert np.all(np.abs(res.n_spanning - 50) < 4 * np.sqrt(100 * 0.25))
    assert set(res.to_dict()) >= {"t_over_nu", "t_over_nu_err"}


def test_conductance_exponent_refuses_bad_input():
    from condperc.circuit import conductance_exponent

    with pytest.raises(condperc.CondpercError, match="sizes"):
        conductance_exponent([8], 10)
    with pytest.raises(condperc.CondpercError, match="samples"):
        conductance_exponent([8, 16], 1)


def test_the_solver_kernels_are_loaded_at_import():
    # a new process's first solve runs no numba compilation or cache load: importing
    # condperc.circuit has run every kernel once (CONDPERC_JIT_WARMUP=0 skips it)
    import os
    import subprocess
    import sys

    code = ("import condperc.circuit._reduce as r, condperc.circuit._kirchhoff as k, "
            "condperc.circuit._solution as s\n"
            "print(all(f.signatures for f in (r._merge_sorted, r._csr, r._block_of_virtual_edge, "
            "r._reduce_sequential, r._undo, k._assemble, s._branch_currents)))")
    for flag, expected in (("1", "True"), ("0", "False")):
        env = {**os.environ, "CONDPERC_JIT_WARMUP": flag}
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             env=env, check=True)
        assert out.stdout.strip() == expected
