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

# one xdist worker runs this module (pytest --dist loadgroup), so its
# module-scoped run is computed once
pytestmark = pytest.mark.xdist_group("mechanics-plotting")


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
    # the spanning clusters are coloured blue if there are any, else the largest
    # cluster orange: as many coloured circles as those clusters hold wires
    # (spanning: a cluster with a wire in the first and one in the last column)
    cols = run.params.cols
    clusters = list(nx.connected_components(run.graph(13)))
    spanning = [c for c in clusters if {w % cols for w in c} >= {0, cols - 1}]
    expect, colour = ((sum(map(len, spanning)), SPANNING) if spanning
                      else (max(map(len, clusters)), LARGEST))
    coloured = np.all(np.isclose(circles.get_facecolors()[:, :3],
                                 matplotlib.colors.to_rgb(colour)), axis=1)
    assert coloured.sum() == expect > 1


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
