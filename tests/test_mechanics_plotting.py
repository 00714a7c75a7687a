"""Tests of condperc.plotting (array snapshots, the paper's Figs. 4-5)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import networkx as nx
import numpy as np
import pytest

import condperc as cp
from condperc.plotting import plot_array, plot_snapshots
from condperc.plotting._array import LARGEST, SPANNING


@pytest.fixture(scope="module")
def run():
    return cp.simulate_etch(cp.preset("paper", rows=8, cols=8), rng=3)


def test_plot_array_draws_every_tip_and_contact(run):
    ax = plot_array(run, 13)
    circles, segments = ax.collections
    assert len(circles.get_offsets()) == run.n_wires
    # tips drawn at their displaced positions, in nm
    np.testing.assert_allclose(circles.get_offsets(), run.tip_positions(13) * 1e9)
    assert len(segments.get_segments()) == run.contacts.count_at(13)
    # the spanning cluster is coloured if there is one, else the largest: as
    # many circles of that colour as the cluster has wires
    stats = cp.cluster_stats(run.edges(13), run.rows, run.cols)
    biggest = max(len(c) for c in nx.connected_components(run.graph(13)))
    colour = SPANNING if stats.spans else LARGEST
    marked = np.all(np.isclose(circles.get_facecolors()[:, :3],
                               matplotlib.colors.to_rgb(colour)), axis=1)
    assert marked.sum() == biggest == stats.largest


def test_plot_snapshots_one_panel_per_time(run, tmp_path):
    axes = plot_snapshots(run, [3, 6, 8, 13])
    fig = axes[0].figure
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(visible) == 4 and list(axes) == visible
    assert visible[0].get_title().startswith("t = 3:")
    fig.savefig(tmp_path / "snap.png")
    assert (tmp_path / "snap.png").stat().st_size > 1000


def test_plot_needs_a_snapshot_time_and_tip_positions(run):
    with pytest.raises(cp.CondpercError, match="snapshot"):
        plot_array(run, 2.5)
    with pytest.raises(cp.CondpercError, match="EtchRun"):
        plot_array(cp.ContactHistory(3, 3), 1.0)
