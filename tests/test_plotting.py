"""condperc.plotting: each figure function returns its Axes and draws what it says."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import shutil
from types import SimpleNamespace

import networkx as nx
import numpy as np
import pandas as pd
import pytest
from _shared import FREE_EXPERIMENT
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.patches import Rectangle

import condperc as cp
from condperc import labdata, plotting
from condperc.experiment import wilson_interval
from condperc.plotting._array import SPANNING
from condperc.plotting._current import contact_currents
from condperc.plotting._style import si_prefix

# one xdist worker runs this module, tests/test_experiment.py and test_report.py (pytest
# --dist loadgroup), so their shared experiment (tests/conftest.py) is computed once
pytestmark = pytest.mark.xdist_group("experiment")

# The free-boundary array of test_experiment (tests/_shared.py): it spans late
# in the etch, so G > 0 there.
CONDUCTS = cp.preset("paper", **FREE_EXPERIMENT)
# The paper preset in the paper's window: nothing spans by t = 13.
STILL = cp.preset("paper", rows=5, cols=5)


@pytest.fixture(scope="module")
def experiment(free_experiment):
    return free_experiment


@pytest.fixture(scope="module")
def still(tmp_path_factory):
    out = tmp_path_factory.mktemp("plot") / "paper"
    return cp.run_experiment(STILL, runs=2, rng=1, out=out, progress=False, figures=False)


def _texts(ax) -> str:
    return "\n".join(t.get_text() for t in ax.texts)


def _labels(ax) -> list[str]:
    return [ln.get_label() for ln in ax.get_lines() if not ln.get_label().startswith("_")]


def _line(ax, label):
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == label]
    return line


# ----------------------------------------------------------------- ensemble

@pytest.mark.parametrize("func", [plotting.plot_conductance, plotting.plot_spanning,
                                  plotting.plot_cluster_sizes])
def test_ensemble_plots_take_a_result_or_its_folder(func, experiment):
    result, out = experiment
    from_result, from_folder = func(result), func(out)
    for ax in (from_result, from_folder):
        assert isinstance(ax, Axes)
        # the model's time has no physical unit: the label says what one unit is
        assert ax.get_xlabel() == "etch time t (unit: v₀ = 50 nm of exposed length)"
    assert _labels(from_result) == _labels(from_folder)
    for a, b in zip(from_result.get_lines(), from_folder.get_lines(), strict=True):
        np.testing.assert_allclose(a.get_ydata(), b.get_ydata(), equal_nan=True)


def test_conductance_draws_runs_band_median_and_mean(experiment):
    result, _ = experiment
    g = result.dataset["conductance_S"].values
    fig_ax = plotting.plot_conductance(result)
    (runs,) = [c for c in fig_ax.collections if isinstance(c, LineCollection)]
    assert len(runs.get_segments()) == g.shape[0]
    np.testing.assert_allclose(_line(fig_ax, "mean").get_ydata(), g.mean(axis=0))
    np.testing.assert_allclose(_line(fig_ax, "median").get_ydata(), np.median(g, axis=0))
    (band,) = [c for c in fig_ax.collections if isinstance(c, PolyCollection)]
    assert band.get_label() == "10–90 % of runs"
    top = band.get_paths()[0].vertices[:, 1].max()
    assert top == pytest.approx(np.percentile(g, 90, axis=0).max())
    # SI prefix on the axis, bias in the title, current on the right
    _, prefix = si_prefix(np.percentile(g, 90, axis=0).max())
    assert fig_ax.get_ylabel() == f"conductance G ({prefix}S)"
    assert "bias 100 mV" in fig_ax.get_title() and "4 runs, 8 × 5, free" in fig_ax.get_title()
    (sec,) = fig_ax.child_axes
    assert sec.get_ylabel().startswith("current I = V G (") and "A)" in sec.get_ylabel()
    # the etch goes past the paper's t = 13, which is marked
    assert any(np.all(np.asarray(ln.get_xdata()) == 13.0) for ln in fig_ax.get_lines())


def test_log_conductance_leaves_out_zeros(experiment):
    result, _ = experiment
    g = result.dataset["conductance_S"].values
    ax = plotting.plot_conductance(result, log=True)
    assert ax.get_yscale() == "log"
    mean = _line(ax, "mean").get_ydata()
    assert np.all(np.isnan(mean[g.mean(axis=0) == 0]))
    assert ax.get_ylim()[0] > 0 and ax.get_ylim()[0] < g[g > 0].min()
    ax.figure.canvas.draw()
    ticks = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
    assert ticks and all(t.endswith("S") for t in ticks)


def test_nothing_conducting_is_said_on_the_figure(still):
    assert not np.any(still.dataset["spans"].values)
    ax = plotting.plot_conductance(still)
    assert "no run conducts by t = 13" in _texts(ax)
    ax = plotting.plot_spanning(still)
    assert "no run spans by t = 13" in _texts(ax)
    high = wilson_interval(0, 2).high
    assert f"P_span < {high:.2g} at 95 %" in _texts(ax)


def test_spanning_band_is_the_wilson_interval(experiment):
    result, _ = experiment
    s = result.summary
    ax = plotting.plot_spanning(result, fit=None)
    (band,) = ax.collections
    v = band.get_paths()[0].vertices
    ci = wilson_interval(result.dataset["spans"].values.sum(axis=0), 4)
    for t, a, b in zip(s["t"], ci.low, ci.high, strict=True):
        ys = v[np.isclose(v[:, 0], t), 1]
        assert ys.min() == pytest.approx(a) and ys.max() == pytest.approx(b)
    np.testing.assert_array_equal(_line(ax, "P_span").get_ydata(), s["p_span"])
    assert ax.get_ylabel() == "spanning probability P_span"


def _summary(t, P, runs=100):
    ci = wilson_interval(np.asarray(P) * runs, runs)
    return SimpleNamespace(params=None, dataset=None, summary=pd.DataFrame(dict(
        t=t, p_span=P, p_span_low=ci.low, p_span_high=ci.high, runs=np.full(len(t), runs))))


def test_an_onset_fit_on_the_last_zero_sample_is_not_drawn():
    t = np.arange(1.0, 17.0)
    P = np.minimum(0.05 * np.maximum(t - 11, 0) ** 1.5, 1)
    bad = cp.scaling.OnsetFit(t_c=11.0, t_c_err=0.0, exponent=1.5, exponent_err=0.0,
                              amplitude=0.05, amplitude_err=0.0, n_points=6, chi2=0.0)
    assert plotting.onset_fit_problem(bad, t, P) == "no error estimate for t_c"
    bad = cp.scaling.OnsetFit(t_c=11.0, t_c_err=0.1, exponent=1.5, exponent_err=0.1,
                              amplitude=0.05, amplitude_err=0.01, n_points=6, chi2=0.0)
    assert plotting.onset_fit_problem(bad, t, P) == "t_c on the last zero sample (t = 11)"
    ax = plotting.plot_spanning(_summary(t, P), fit=bad)
    assert not any("t_c =" in lab for lab in _labels(ax))
    assert "onset fit not shown:\nt_c on the last zero sample (t = 11)" in _labels(ax)


def test_a_well_posed_onset_fit_is_drawn():
    t = np.arange(1.0, 17.0)
    P = np.minimum(0.01 * np.maximum(t - 7.5, 0) ** 2, 1)
    ax = plotting.plot_spanning(_summary(t, P, runs=1000))
    (fit,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("a (t − t_c)^x")]
    assert "t_c = 7.50" in fit.get_label() and "x = 2.00" in fit.get_label()
    assert min(fit.get_xdata()) == pytest.approx(7.5, abs=0.05)


def test_cluster_sizes_stack_to_one(experiment):
    result, _ = experiment
    frac = result.dataset["size_fraction"].values.mean(axis=0)
    used = np.nonzero(frac.max(axis=0) > 0)[0]
    ax = plotting.plot_cluster_sizes(result)
    assert len(ax.collections) == used.size
    top = ax.collections[-1].get_paths()[0].vertices[:, 1].max()
    assert top == pytest.approx(1.0)
    assert [t.get_text() for t in ax.get_legend().get_texts()][-1] == "1"  # singles at the bottom


def test_fss_draws_one_curve_per_size_and_the_collapse(experiment, still):
    result, out = experiment
    data = {5: still, 8: out}
    ax = plotting.plot_fss(data)
    assert _labels(ax) == ["L = 5 (2 runs)", "L = 8 (4 runs)"]
    collapse = cp.scaling.CollapseFit(p_c=12.0, p_c_err=0.1, nu=1.33, nu_err=0.1,
                                      chi2_per_dof=1.0, n_points=10, n_bootstrap=10,
                                      sizes=(5, 8), order=3)
    ax = plotting.plot_fss(data, collapse=collapse)
    np.testing.assert_allclose(_line(ax, "L = 8 (4 runs)").get_xdata(),
                               (result.times - 12.0) * 8 ** (1 / 1.33))
    assert ax.get_xlabel() == "scaling variable (t − t_c) L^(1/ν)"


# -------------------------------------------------------------------- array

def test_snapshot_times_show_first_contacts_first_spanning_and_the_end(experiment):
    run = experiment[0].example_run
    times = plotting.snapshot_times(run)
    spans = [cp.cluster_stats(run.edges(t), run.rows, run.cols).spans for t in run.times]
    first_span = run.times[int(np.argmax(spans))]
    first_contact = run.contacts.t_on[0]
    assert len(times) == 4 and times[-1] == run.times[-1] == CONDUCTS.t_max
    assert first_span in times
    assert times[0] == run.times[np.searchsorted(run.times, first_contact)]


def test_snapshot_times_when_the_first_contact_is_at_the_last_time():
    # snapshots t = 1..6, two contacts forming at t = 5.5; before, the gap filling
    # took the argmax of no gaps and raised
    run = cp.ContactHistory(4, 4, cp.Contacts([0, 4], [1, 5], [5.5, 5.5]),
                            np.arange(1.0, 7.0))
    assert plotting.snapshot_times(run) == [5.0, 6.0]  # the last time without, the first with


def test_snapshots_draw_electrodes_scale_bar_and_a_legend(experiment):
    result, out = experiment
    for data in (result, out):
        axes = plotting.plot_snapshots(data)
        assert len(axes) == 4 and all(isinstance(a, Axes) for a in axes)
        for a in axes:
            assert sum(isinstance(p, Rectangle) for p in a.patches) == 2  # the electrodes
            assert any(t.get_text().endswith(" nm") for t in a.texts)     # the scale bar
        fig = axes[0].figure
        assert fig.get_suptitle().startswith("run 0: 8 × 5 array")
        legend = [t.get_text() for t in fig.legends[0].get_texts()]
        assert "spanning cluster" in legend and "electrode" in legend
        assert axes[-1].get_title().startswith("t = 16:")


def test_plot_array_colours_the_spanning_cluster(experiment):
    run = experiment[0].example_run
    t = float(run.times[-1])
    ax = plotting.plot_array(run, t, run=0)
    circles = ax.collections[0]
    np.testing.assert_allclose(circles.get_offsets(), run.tip_positions(t) * 1e9)
    g = run.graph(t)
    left = set(range(0, run.n_wires, run.cols))
    right = {k + run.cols - 1 for k in left}
    spanning = sum(len(c) for c in nx.connected_components(g) if c & left and c & right)
    assert spanning > 0
    blue = np.all(np.isclose(circles.get_facecolors()[:, :3],
                             matplotlib.colors.to_rgb(SPANNING)), axis=1)
    assert blue.sum() == spanning
    assert ax.get_title().startswith(f"run 0, t = {t:g}: {run.contacts.count_at(t)} contacts")


def test_current_map_colours_contacts_by_their_current(experiment):
    result, out = experiment
    run = result.example_run
    t = float(run.times[-1])
    current, net, sol = contact_currents(run, t)
    # independently: potential difference over each contact's resistance
    phi = net.wire_potentials(sol.potentials)
    e = run.edges(t)
    r = cp.circuit.contact_resistances(run)[: len(e)]
    expected = np.nan_to_num((phi[e[:, 0]] - phi[e[:, 1]]) / r)
    np.testing.assert_allclose(current, expected, rtol=1e-9, atol=1e-12 * np.abs(current).max())
    assert sol.voltage == CONDUCTS.bias_voltage
    ax = plotting.plot_current_map(out, t)
    coloured = [c for c in ax.collections if isinstance(c, LineCollection) and
                c.get_array() is not None]
    (lc,) = coloured
    assert lc.get_array().max() == pytest.approx(np.abs(current).max())
    assert "I = " in ax.get_title() and "at 100 mV" in ax.get_title()
    colorbar = ax.figure.axes[-1]
    assert colorbar.get_ylabel() == "|current through contact|"
    ax.figure.canvas.draw()
    ticks = [t.get_text() for t in colorbar.get_yticklabels() if t.get_text()]
    assert ticks and all(t.endswith("A") for t in ticks)


def test_current_map_of_an_array_that_does_not_conduct(still):
    ax = plotting.plot_current_map(still)
    assert "no current" in _texts(ax)


# ---------------------------------------------------------------------- lab

@pytest.fixture(scope="module")
def lab_fit():
    model = labdata.demo_model()
    curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
                                    current_scale=2.5, times_s=np.linspace(0, 1800, 240),
                                    noise_A=1e-5, rng=1)
    return labdata.fit(curve, model)


def test_lab_fit_linear_and_log_with_the_legend_off_the_data(lab_fit):
    for log in (False, True):
        ax = plotting.plot_lab_fit(lab_fit, log=log)
        assert ax.get_yscale() == ("log" if log else "linear")
        ax.figure.canvas.draw()
        legend = ax.get_legend().get_window_extent()
        assert legend.y1 < ax.get_window_extent().y0  # below the axes, not on the data
        assert ax.get_xlabel() == "time (s)"
    assert ax.get_ylim()[0] > 0
    ax = plotting.plot_lab_residuals(lab_fit)
    (points,) = [ln for ln in ax.get_lines() if ln.get_label() == "lab − model"]
    # data in A, tick labels in µA
    np.testing.assert_allclose(points.get_ydata(), lab_fit.residuals_A)
    assert ax.get_ylabel() == "lab − model (µA)"


def test_conductance_fit_is_drawn_as_conductance():
    # G = I/V: 3 x the demo current at 0.3 V, against the model at 0.1 V
    import dataclasses

    model = dataclasses.replace(labdata.demo_model(), bias_voltage=0.1)
    c = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
                                current_scale=2.5, times_s=np.linspace(0, 1800, 240),
                                noise_A=1e-5, rng=1)
    lab = labdata.LabCurve(c.time_s, 3.0 * c.current_A, voltage_V=np.full(240, 0.3))
    fit = labdata.fit(lab, model, quantity="conductance")
    for log, label in ((False, "conductance G (mS)"), (True, "conductance G")):
        ax = plotting.plot_lab_fit(fit, log=log)
        assert ax.get_ylabel() == label  # lab G up to 22.6 mS: an mS axis
        (points,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("lab curve")]
        # the file's I / V, in S (the log axis leaves out values <= 0)
        g, shown = lab.current_A / 0.3, np.asarray(points.get_ydata())
        kept = g > 0 if log else np.ones(g.size, dtype=bool)
        np.testing.assert_array_equal(np.isfinite(shown), kept)
        np.testing.assert_allclose(shown[kept], g[kept], rtol=1e-12)
    ax.figure.canvas.draw()
    assert all(t.get_text().endswith("S") for t in ax.get_yticklabels() if t.get_text())
    ax = plotting.plot_lab_residuals(fit)
    (points,) = [ln for ln in ax.get_lines() if ln.get_label() == "lab − model"]
    np.testing.assert_allclose(points.get_ydata(), fit.residuals_A / 0.1, rtol=1e-12)
    assert ax.get_ylabel() == "lab − model (µS)"


# -------------------------------------------------------------------- files

def test_save_figure_writes_png_and_pdf_with_the_caption(tmp_path, experiment, full_figures):
    from matplotlib.image import imread

    ax = plotting.plot_spanning(experiment[0])
    paths = plotting.save_figure(ax.figure, tmp_path / "p.png", caption="P_span of 4 runs.")
    assert set(paths) == {"png", "pdf"}
    assert plotting.read_caption(paths["png"]) == "P_span of 4 runs."
    pdf = paths["pdf"].read_bytes()
    assert pdf.startswith(b"%PDF")
    assert b"/FontFile2" in pdf and b"/Type3" not in pdf  # text as TrueType, not Type 3 glyphs
    # one 8.5 cm column at 200 dpi (give or take the tight bounding box)
    width = imread(paths["png"]).shape[1]
    assert 600 < width < 720
    assert not list(tmp_path.glob(".*.tmp*"))


def test_a_failed_save_leaves_the_old_file(tmp_path, experiment, monkeypatch):
    ax = plotting.plot_spanning(experiment[0])
    fig = ax.figure
    path = tmp_path / "p.png"
    plotting.save_figure(fig, path, caption="first", vector=None)
    before = path.read_bytes()

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(fig, "savefig", broken)
    # the write failure is one line naming the file (condperc._io)
    with pytest.raises(cp.CondpercError, match=r"p\.png: cannot write"):
        plotting.save_figure(fig, path, caption="second", vector=None)
    assert path.read_bytes() == before
    assert not list(tmp_path.glob(".*.tmp*"))


def test_the_experiment_folder_gets_every_figure(experiment):
    from PIL import Image

    result, out = experiment
    figs = out / "figures"
    names = {p.name for p in figs.iterdir()}
    for stem in ("p_span", "conductance", "cluster_sizes", "snapshots", "current_map"):
        assert {f"{stem}.png", f"{stem}.pdf"} <= names
        assert "4 runs of a 8 x 5 array" in plotting.read_caption(figs / f"{stem}.png")
    with Image.open(figs / "etch.gif") as gif:
        assert gif.size[0] >= 800
        assert gif.n_frames == len(result.times)


def test_movie_without_ffmpeg_says_so_in_one_line(tmp_path, experiment, monkeypatch,
                                                 full_figures):
    import matplotlib.animation as animation

    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    run = experiment[0].example_run
    out = plotting.save_movie(run, tmp_path / "m.gif", times=run.times[-3:], width_px=820)
    assert set(out) == {"gif", "note"} and "GIF only" in out["note"]
    from PIL import Image

    with Image.open(out["gif"]) as gif:
        assert gif.size[0] == 820 and gif.n_frames == 3


@pytest.mark.skipif(shutil.which("ffmpeg") is None,
                    reason="ffmpeg is not installed (apt-get install ffmpeg)")
def test_movie_is_also_an_mp4_with_ffmpeg(tmp_path, experiment, full_figures):
    run = experiment[0].example_run
    out = plotting.save_movie(run, tmp_path / "m.gif", times=run.times[-3:])
    assert set(out) == {"gif", "mp4"}
    assert out["mp4"].read_bytes()[4:8] == b"ftyp"  # an ISO media (MP4) file
