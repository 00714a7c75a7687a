"""The example scripts run (small settings) and say what they found."""

import importlib.util
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from _shared import FREE_EXPERIMENT, FREE_EXPERIMENT_SEED

import condperc as cp

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_virtual_etch_experiment(tmp_path, capsys):
    _load("virtual_etch_experiment").main(["--runs", "2", "--size", "5", "--t-max", "16",
                                           "--workers", "1", "--out", str(tmp_path / "o")])
    out = capsys.readouterr().out
    assert "p_span" in out and "figures in" in out
    assert (tmp_path / "o" / "summary.csv").exists()


@pytest.mark.xdist_group("paper-study")  # tests/test_study.py
def test_paper_study_example(paper_study):
    # the session's study is this example's run (tests/conftest.py): what it printed
    printed = paper_study.with_suffix(".out").read_text(encoding="utf-8")
    assert "Exponents, side by side" in printed
    assert printed == (paper_study / "report.md").read_text(encoding="utf-8") + "\n"


def test_html_report_is_well_formed(tmp_path):
    from html.parser import HTMLParser

    from condperc._report import Report

    rep = Report("t <&> title")
    rep.heading("h")
    rep.table(["a", "b"], [["1", "<2>"]])
    rep.figure("x.png", "cap & tion")
    text = rep.to_html()
    stack = []

    class Check(HTMLParser):
        def handle_starttag(self, tag, attrs):
            if tag not in ("meta", "img", "br"):
                stack.append(tag)

        def handle_endtag(self, tag):
            assert stack.pop() == tag

    Check().feed(text)
    assert stack == []
    assert "&lt;2&gt;" in text and "cap &amp; tion" in text


@pytest.mark.slow
def test_sheet_conductance_fss_example(capsys):
    # two tiny sizes, one run each, etched until free arrays of these sizes span (the
    # sliding model's P_span reaches 1 by t = 15-18 at L = 8..24, README): the table
    # has both presets and every size, and the four-point sheet conductance is
    # positive exactly when the run spans
    found = _load("sheet_conductance_fss").main(["--sizes", "5,6", "--runs", "1",
                                                 "--t-max", "18"])
    out = capsys.readouterr().out
    assert "paper: mean G_sheet (S/sq)" in out and "gold: mean G_sheet (S/sq)" in out
    assert "L = 5" in out and "L = 6" in out
    for _, g_sheet, _, p_span in found.values():
        np.testing.assert_array_equal(g_sheet > 0, p_span > 0)
    assert all(found[name, 6][3][-1] == 1.0 for name in ("paper", "gold"))


def test_spanning_times(tmp_path, capsys):
    # the shared free experiment's array and seed: its first three runs span
    # between t = 9.95 and 10.85 (tests/_shared.py), so P_span(13) = 1
    out = tmp_path / "a"
    cp.run_experiment(cp.preset("paper", **FREE_EXPERIMENT), runs=3, rng=FREE_EXPERIMENT_SEED,
                      out=out, progress=False, figures=False)
    example = _load("spanning_times")
    rows = example.main([str(out), "--figure", str(tmp_path / "st.png"), "--bootstrap", "20"])
    printed = capsys.readouterr().out
    (params, times, width, error), = rows
    assert times.shape == (3,) and np.all((9.9 < times) & (times <= 11.0))
    assert "   1.00   1.00   1.00" in printed
    assert np.isclose(width, example.iqr(times)) and np.isfinite(error)
    assert (tmp_path / "st.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # oracle: networkx on each run's contact graph, which joins the first and the
    # last column at the spanning time and not at the contact time before it
    cols = params.cols
    for f, t_span in zip(sorted((out / "contacts").glob("run-*.npz")), times, strict=True):
        run = cp.load_run(f)

        def spans(t, run=run):
            g = run.graph(t)
            left = [w for w in g if w % cols == 0]
            right = {w for w in g if w % cols == cols - 1}
            return any(right & nx.node_connected_component(g, w) for w in left)

        before = run.contacts.t_on[run.contacts.t_on < t_span].max()
        assert spans(t_span) and not spans(before)


def test_spanning_times_needs_runs(tmp_path, capsys):
    # bad input: exit status 2 and one line naming the folder, as every command
    with pytest.raises(SystemExit) as exit_:
        _load("spanning_times").main([str(tmp_path)])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].endswith(f"{tmp_path}: no runs (contacts/run-*.npz) "
                                             "in this folder")


def test_spanning_times_refuses_a_periodic_array(tmp_path, capsys):
    # a periodic array has no electrodes (README, boundary), so no experiment
    # writes one; a run saved by hand into a folder is refused and nothing drawn
    (tmp_path / "p" / "contacts").mkdir(parents=True)
    run = cp.simulate_etch(cp.preset("paper", rows=10, cols=10, boundary="periodic",
                                     t_max=2.0), rng=1)
    run.save(tmp_path / "p" / "contacts" / "run-00000.npz")
    out = tmp_path / "p"
    with pytest.raises(SystemExit) as exit_:
        _load("spanning_times").main([str(out), "--figure", str(tmp_path / "st.png")])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "a periodic array has no electrodes, so no spanning time" in err[0]
    assert not (tmp_path / "st.png").exists()
