"""Cluster statistics and history statistics against a slow networkx reference.

Reference values come from ``condperc.percolation._reference`` (networkx
``connected_components`` and the definitions, evaluated literally), from
hand counts on small arrays (stated inline), and from exact results of
bond percolation (binomial bond counts; self-duality of L x (L+1) arrays).
"""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import condperc as cp
from condperc.percolation import (
    ClusterStats,
    cluster_stats,
    history_stats,
    lattice_bonds,
    random_bond_history,
)
from condperc.percolation._reference import (
    cluster_sizes_reference,
    cluster_stats_reference,
    lattice_pairs_reference,
)


def _same(a: ClusterStats, b: ClusterStats) -> bool:
    """Field-by-field equality in which NaN equals NaN (periodic spanning)."""
    for x, y in zip(vars(a).values(), vars(b).values(), strict=True):
        if isinstance(x, float) and math.isnan(x):
            if not (isinstance(y, float) and math.isnan(y)):
                return False
        elif x != y or type(x) is not type(y):
            return False
    return True


def _random_contacts(rng, rows, cols, m):
    """Lattice bonds, diagonal and long-range pairs, duplicates and reversed pairs."""
    n = rows * cols
    kinds = []
    bonds = lattice_bonds(rows, cols)
    if len(bonds):
        kinds.append(bonds[rng.integers(len(bonds), size=m)])
    r, c = rng.integers(rows, size=m), rng.integers(cols, size=m)
    ok = (r + 1 < rows) & (c + 1 < cols)
    diag = np.column_stack((r * cols + c, (r + 1) * cols + c + 1))[ok]
    kinds.append(diag)
    if n > 1:
        a, b = rng.integers(n, size=m // 4 + 1), rng.integers(n, size=m // 4 + 1)
        kinds.append(np.column_stack((a, b))[a != b])
    e = np.concatenate(kinds)
    e = e[rng.permutation(len(e))[:m]]
    if len(e) == 0:
        return np.empty((0, 2), np.int64)
    dup = e[rng.integers(len(e), size=len(e) // 5 + 1)]  # duplicates
    e = np.concatenate((e, dup[:, ::-1], dup))  # and reversed pairs
    return e[rng.permutation(len(e))]


SHAPES = [(1, 1), (1, 2), (1, 9), (9, 1), (2, 2), (3, 3), (4, 7), (7, 4), (10, 11)]


@pytest.mark.parametrize(("rows", "cols"), SHAPES)
@pytest.mark.parametrize("boundary", ["rigid", "periodic"])
@pytest.mark.parametrize("seed", range(4))
def test_cluster_stats_matches_reference(rows, cols, boundary, seed):
    rng = np.random.default_rng([seed, rows, cols])
    for m in (0, 1, rows * cols // 2, 2 * rows * cols):
        e = _random_contacts(rng, rows, cols, m)
        got = cluster_stats(e, rows, cols, boundary=boundary)
        want = cluster_stats_reference(e, rows, cols, boundary=boundary)
        assert _same(got, want), (e.tolist(), got, want)


@settings(max_examples=60, deadline=None)
@given(
    rows=st.integers(1, 6),
    cols=st.integers(1, 6),
    data=st.data(),
)
def test_cluster_stats_matches_reference_hypothesis(rows, cols, data):
    n = rows * cols
    if n == 1:
        pairs = []
    else:
        pair = st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)).filter(
            lambda p: p[0] != p[1]
        )
        pairs = data.draw(st.lists(pair, max_size=3 * n))
    e = np.array(pairs, dtype=np.int64).reshape(-1, 2)
    assert _same(cluster_stats(e, rows, cols), cluster_stats_reference(e, rows, cols))


def test_hand_counted_example():
    # 3 x 3 array, wires numbered row by row:
    #   0 - 1   2        contacts 0-1, 1-4 (lattice bonds), 4-8 (diagonal),
    #       |            2-5 (lattice bond) and 5-2, 2-5 again (the same contact).
    #   3   4   5        Clusters {0,1,4,8}, {2,5}, {3}, {6}, {7}: 5 clusters,
    #        \ |         largest 4.  {0,1,4,8} touches columns 0 and 2: spans,
    #   6   7   8        strength 4/9; rows 0 and 2: spans vertically too.
    e = [[0, 1], [1, 4], [4, 8], [2, 5], [5, 2], [2, 5]]
    s = cluster_stats(e, 3, 3)
    # S over non-spanning clusters {2,5},{3},{6},{7}: (4+1+1+1)/(2+1+1+1) = 7/5.
    # p: 3 distinct lattice bonds (0-1, 1-4, 2-5) of 3*2 + 3*2 = 12.
    assert s == ClusterStats(
        spans=True,
        spans_vertical=True,
        largest=4,
        n_clusters=5,
        mean_size=7 / 5,
        strength=4 / 9,
        p_contact=3 / 12,
    )


def test_diagonal_contacts_connect_but_do_not_count_as_bonds():
    # A staircase of diagonal contacts 0-4-8 on 3 x 3 joins column 0 to
    # column 2 while no lattice bond is in contact: spans, p = 0.
    s = cluster_stats([[0, 4], [8, 4]], 3, 3)
    assert s.spans and s.spans_vertical and s.largest == 3 and s.p_contact == 0.0


@pytest.mark.parametrize(("rows", "cols"), [(1, 1), (1, 5), (5, 1), (4, 6)])
def test_empty_graph(rows, cols):
    n = rows * cols
    s = cluster_stats(np.empty((0, 2)), rows, cols)
    # Every wire alone: n clusters of size 1.  With one column each wire
    # touches column 0 and column cols-1, so it spans (and S has no terms).
    assert (s.n_clusters, s.largest) == (n, 1)
    assert s.spans is (cols == 1) and s.spans_vertical is (rows == 1)
    assert s.strength == (1.0 if cols == 1 else 0.0)
    assert s.mean_size == (0.0 if cols == 1 else 1.0)
    assert math.isnan(s.p_contact) if n == 1 else s.p_contact == 0.0
    assert _same(cluster_stats([], rows, cols), s)


def test_full_lattice():
    # Every bond present: one cluster of all 20 wires, which spans; no
    # non-spanning cluster is left, so S = 0 by definition.
    s = cluster_stats(lattice_bonds(4, 5), 4, 5)
    assert s == ClusterStats(True, True, 20, 1, 0.0, 1.0, 1.0)


def test_periodic_wrap_pairs_are_bonds_and_spanning_is_nan():
    # On a periodic 3 x 4 array the pair (0, 3) wraps around the row: a
    # lattice bond, one of 3*4 + 4*3 = 24.  On the open array it is a
    # long-range contact: connectivity only, p = 0.
    per = cluster_stats([[0, 3]], 3, 4, boundary="periodic")
    assert per.p_contact == 1 / 24 and per.n_clusters == 11
    assert math.isnan(per.spans) and math.isnan(per.strength)
    assert cluster_stats([[0, 3]], 3, 4).p_contact == 0.0
    assert len(lattice_bonds(3, 4, boundary="periodic")) == 24
    with pytest.warns(DeprecationWarning, match=r"lattice_bonds\(periodic=...\) is deprecated"):
        old = lattice_bonds(3, 4, periodic=True)
    np.testing.assert_array_equal(old, lattice_bonds(3, 4, boundary="periodic"))
    with pytest.warns(DeprecationWarning):
        np.testing.assert_array_equal(lattice_bonds(3, 4, periodic=False), lattice_bonds(3, 4))
    assert {frozenset(p) for p in lattice_bonds(3, 4, boundary="periodic").tolist()} == (
        lattice_pairs_reference(3, 4, periodic=True)
    )


@pytest.mark.parametrize(("rows", "cols"), [(1, 1), (1, 8), (8, 1), (6, 7), (12, 13)])
@pytest.mark.parametrize("boundary", ["free", "periodic"])
def test_history_stats_equals_cluster_stats_at_every_time(rows, cols, boundary):
    rng = np.random.default_rng(rows * 100 + cols)
    e = _random_contacts(rng, rows, cols, 3 * rows * cols)
    t_on = rng.choice([0.1, 0.25, 0.5, 0.5, 0.7, 0.9], size=len(e))  # ties too
    h = cp.ContactHistory(rows, cols, cp.Contacts(e[:, 0], e[:, 1], t_on), boundary=boundary)
    times = [0.5, -1.0, 0.0, 0.1, 0.3, 0.5, 2.0, 0.9, 0.7, 0.25]  # unsorted, repeated
    hs = history_stats(h, times)
    assert hs.times.tolist() == times
    for k, t in enumerate(times):
        snap = h.edges(t)
        want = cluster_stats(snap, rows, cols, boundary=boundary)
        assert _same(hs.at(k), want), (t, hs.at(k), want)
        assert _same(want, cluster_stats_reference(snap, rows, cols, boundary=boundary))
        assert hs.n_contacts[k] == len(snap)
        sizes, counts = hs.cluster_sizes(k)
        assert dict(zip(sizes.tolist(), counts.tolist(), strict=True)) == (
            cluster_sizes_reference(snap, rows, cols)
        )
        assert (sizes * counts).sum() == rows * cols
        s, ns = hs.size_distribution(k)
        if ns.size:
            assert (s**2 * ns).sum() / (s * ns).sum() == pytest.approx(hs.mean_size[k], rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(
    rows=st.integers(1, 5),
    cols=st.integers(1, 5),
    periodic=st.booleans(),
    data=st.data(),
)
def test_history_stats_equals_cluster_stats_hypothesis(rows, cols, periodic, data):
    n = rows * cols
    boundary = "periodic" if periodic else "free"
    if n == 1:
        contacts = cp.Contacts.empty()
    else:
        pair = st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)).filter(
            lambda q: q[0] != q[1]
        )
        pairs = data.draw(st.lists(pair, max_size=3 * n))
        t_on = data.draw(
            st.lists(
                st.sampled_from([0.0, 0.2, 0.5, 1.0]), min_size=len(pairs), max_size=len(pairs)
            )
        )
        e = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        contacts = cp.Contacts(e[:, 0], e[:, 1], np.array(t_on, dtype=float))
    h = cp.ContactHistory(rows, cols, contacts, boundary=boundary)
    times = [1.0, 0.0, 0.3, 0.2, -0.5, 0.5]
    hs = history_stats(h, times)
    for k, t in enumerate(times):
        want = cluster_stats(h.edges(t), rows, cols, boundary=boundary)
        assert _same(hs.at(k), want)
        assert _same(want, cluster_stats_reference(h.edges(t), rows, cols, boundary=boundary))


def test_history_stats_size_table_over_many_times():
    # 300 times on a 40 x 40 bond history: the compressed size table grows
    # past its first allocation.  Every time: the sizes account for all
    # 1600 wires and the largest size is ``largest``; every 25th time: the
    # table equals networkx's component sizes.
    h = random_bond_history(40, 40, rng=8)
    times = np.linspace(0.0, 1.0, 300)
    hs = history_stats(h, times)
    for k, t in enumerate(times):
        sizes, counts = hs.cluster_sizes(k)
        assert (sizes * counts).sum() == 1600 and sizes[-1] == hs.largest[k]
        assert np.all(np.diff(sizes) > 0) and np.all(counts > 0)
        if k % 25 == 0:
            ref = cluster_sizes_reference(h.edges(t), 40, 40)
            assert dict(zip(sizes.tolist(), counts.tolist(), strict=True)) == ref
            s_ns, ns = hs.cluster_sizes(k, spanning=False)
            spanning_mass = (sizes * counts).sum() - (s_ns * ns).sum()
            assert spanning_mass == round(hs.strength[k] * 1600)


def test_history_stats_default_times_and_arrays_read_only():
    h = random_bond_history(5, 6, rng=3, times=[0.2, 0.8])
    hs = history_stats(h)
    assert hs.times.tolist() == [0.2, 0.8] and len(hs) == 2
    with pytest.raises(ValueError, match="read-only"):
        hs.largest[0] = 0
    with pytest.raises(cp.CondpercError, match="k: must be an index"):
        hs.at(2)


def test_random_bond_history_is_bond_percolation():
    rows, cols = 100, 100
    h = random_bond_history(rows, cols, rng=11)
    n_bonds = rows * (cols - 1) + cols * (rows - 1)  # 19800
    # Every lattice bond exactly once, with a time in [0, 1).
    assert len(h.contacts) == n_bonds
    pairs = {(int(a), int(b)) for a, b in zip(h.contacts.i, h.contacts.j, strict=True)}
    assert pairs == {tuple(sorted(p)) for p in lattice_pairs_reference(rows, cols)}
    assert 0.0 <= h.contacts.t_on.min() and h.contacts.t_on.max() < 1.0
    # At time p the number present is Binomial(B, p): p_contact within 4
    # sigma = 4 sqrt(p(1-p)/B) (0.0130 at p = 0.3) of p.
    hs = history_stats(h, [0.3, 0.5])
    for p, got in zip([0.3, 0.5], hs.p_contact, strict=True):
        assert abs(got - p) < 4 * math.sqrt(p * (1 - p) / n_bonds)
    # Same seed, same history; periodic adds the 2 * 100 wrap bonds.
    assert np.array_equal(random_bond_history(rows, cols, rng=11).contacts.t_on, h.contacts.t_on)
    assert len(random_bond_history(rows, cols, rng=1, boundary="periodic").contacts) == 20000


def test_crossing_probability_exactly_half_by_enumeration():
    # L = 2: a 2 x 3 array has 2*2 + 3*1 = 7 bonds.  At p = 1/2 every one of
    # the 2**7 configurations is equally likely; self-duality of L x (L+1)
    # (Bollobás & Riordan 2006) says exactly half of them cross left to right.
    bonds = lattice_bonds(2, 3)
    crossing = sum(
        cluster_stats(bonds[np.array(mask, bool)], 2, 3).spans
        for mask in itertools.product([False, True], repeat=len(bonds))
    )
    assert crossing == 64


def test_crossing_probability_exactly_half_by_enumeration_l3():
    # L = 3: 3 x 4 has 3*3 + 4*2 = 17 bonds, 2**17 = 131072 configurations;
    # exactly 65536 cross (self-duality).  The kernel behind cluster_stats
    # is called directly to keep this under 2 s.
    from condperc.percolation._kernels import sweep

    bonds = lattice_bonds(3, 4)
    bits = np.arange(len(bonds))
    stop = np.zeros(1, np.int64)
    crossing = 0
    for m in range(2 ** len(bonds)):
        e = bonds[((m >> bits) & 1).astype(bool)]
        stop[0] = len(e)
        i, j = e[:, 0].copy(), e[:, 1].copy()
        i.setflags(write=False)  # as cluster_stats passes them: one compilation
        j.setflags(write=False)
        counters, _, _ = sweep(3, 4, i, j, stop, False)
        crossing += counters[0, 3] > 0
    assert crossing == 2**16


def test_crossing_probability_half_monte_carlo():
    # 2000 independent 16 x 17 arrays at p = 1/2: the crossing count is
    # Binomial(2000, 1/2), sigma of the fraction = sqrt(0.25/2000) = 0.0112;
    # accept within 3 sigma.
    rng = np.random.default_rng(2024)
    n = 2000
    spans = [history_stats(random_bond_history(16, 17, rng=rng), [0.5]).spans[0] for _ in range(n)]
    assert abs(np.mean(spans) - 0.5) < 3 * math.sqrt(0.25 / n)


@pytest.mark.parametrize(
    ("edges", "match"),
    [
        (np.zeros(3), r"edges: must have shape \(M, 2\)"),
        (np.zeros((2, 3)), r"edges: must have shape \(M, 2\)"),
        ([[0, 1], [1, np.nan]], "edges: row 1 contains NaN"),
        ([[0, 1], [0.5, 2]], "edges: row 1 is not a pair of integers"),
        ([[0, 1], [2, 3], [-1, 2]], r"edges: row 2 has a wire index outside \[0, 11\]"),
        ([[0, 12]], r"edges: row 0 has a wire index outside \[0, 11\]"),
        ([[3, 3]], "edges: row 0 joins wire 3 to itself"),
        ([["a", "b"]], "edges: must hold integer wire indices"),
        ([[True, False]], "edges: must hold integer wire indices"),
    ],
)
def test_cluster_stats_bad_edges(edges, match):
    with pytest.raises(cp.CondpercError, match=match):
        cluster_stats(edges, 3, 4)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"rows": 0, "cols": 3}, "rows: must be a positive integer"),
        ({"rows": True, "cols": 3}, "rows: must be a positive integer"),
        ({"rows": 3, "cols": 2.5}, "cols: must be a positive integer"),
        ({"rows": 3, "cols": 3, "boundary": "torus"}, "boundary: must be one of"),
    ],
)
def test_cluster_stats_bad_shape(kwargs, match):
    with pytest.raises(cp.CondpercError, match=match):
        cluster_stats([], **kwargs)


def test_history_stats_bad_input():
    h = random_bond_history(3, 3, rng=0)
    with pytest.raises(cp.CondpercError, match="history: must be a condperc ContactHistory"):
        history_stats(np.zeros((3, 2)), [0.5])
    with pytest.raises(cp.CondpercError, match=r"times: element 1 is not finite \(nan\)"):
        history_stats(h, [0.1, np.nan])
    with pytest.raises(cp.CondpercError, match="times: must be one-dimensional"):
        history_stats(h, [[0.1, 0.2]])
    with pytest.raises(cp.CondpercError, match="rng: not a seed or Generator"):
        random_bond_history(3, 3, rng="seven")


@pytest.mark.parametrize("boundary", ["rigid", "periodic"])
def test_history_stats_on_a_mechanics_etch_run(boundary):
    # An EtchRun from the mechanics is a ContactHistory: the same exact
    # agreement with the networkx reference at each of its etch times.
    simulate_etch = getattr(cp, "simulate_etch", None)
    if simulate_etch is None:
        pytest.skip("condperc.simulate_etch is not in this checkout")
    run = simulate_etch(cp.preset("paper", rows=6, cols=6, boundary=boundary), rng=3)
    assert isinstance(run, cp.ContactHistory) and len(run.contacts) > 0
    hs = history_stats(run)
    for k, t in enumerate(run.times):
        want = cluster_stats_reference(run.edges(t), 6, 6, boundary=boundary)
        assert _same(hs.at(k), want), (t, hs.at(k), want)
