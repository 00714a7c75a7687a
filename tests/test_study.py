"""``condperc paper``: the report and its side-by-side tables."""

import json

import pytest
from _browser import needs_browser, open_in_browser

import condperc as cp
from condperc.cli.main import main

# with the other readers of the session's paper study (tests/conftest.py), on one
# xdist worker (pytest --dist loadgroup): the other worker need not wait for it
pytestmark = pytest.mark.xdist_group("paper-study")

MODELS = ("sliding", "welded")


@pytest.fixture(scope="module")
def study(paper_study):
    """The study ``condperc paper --runs 3 --size 6 --sizes 5,6 --fss-runs 3 --bootstrap 20``.

    (tests/conftest.py: written once per session through examples/paper_study.py,
    the same ``run_paper_study`` call; tests/test_faults.py runs ``condperc paper``
    itself on a copy.)
    """
    return paper_study


def test_report_files(study):
    for name in ("report.md", "report.html", "report.json"):
        assert (study / name).stat().st_size > 500
    assert (study / "figures" / "models.png").stat().st_size > 10_000
    for model in MODELS:
        figs = {p.name for p in (study / "figures" / model).iterdir()}
        assert {"fig4_5x5.png", "fig5_paper.png", "fig6_paper.png", "fig7_paper.png",
                "fig8_paper.png", "conductance_paper.png", "fig6_gold.png", "fss.png"} <= figs
        # each preset of each model is a complete experiment folder
        for name in ("paper", "gold", "size-5", "size-6"):
            assert (study / model / name / "runs.nc").exists()


def test_report_sets_the_paper_beside_the_exact_values(study):
    text = (study / "report.md").read_text()
    # the paper's values (Silverberg 2008, Sec. 4) and exact 2D percolation (docs/references.md)
    for paper_value in ("| β | 2.1 |", "| γ | 0.57 |", "| Δ | 2.7 |", "| α | -2.8 |",
                        "| ν | 2.4 |", "| δ | 1.3 |", "| t_c (onset fit) | 4 |"):
        assert paper_value in text
    for exact in ("0.1389", "2.3889", "2.5278", "-0.6667", "1.3333", "18.2000"):
        assert exact in text
    assert "44 pN" in text and "4.42 pN" in text  # the audit table
    assert "Where the paper and condperc differ" in text
    # the text names the size that was run (6 x 6 here), not the default's
    assert "one 6 x 6 array" in text and "20 x 20" not in text


def test_ill_posed_fits_are_said_not_invented(study):
    data = json.loads((study / "report.json").read_text())
    assert data["contact_models"] == list(MODELS)
    for model in MODELS:
        for name in ("paper", "gold"):
            if data[model][name]["p_span_final"] == 0:
                assert data[model][name]["t_c"] is None
                assert "no onset" in data[model][name]["problems"]["onset"]


def test_the_collapse_errors_come_from_the_asked_resamples(study):
    # --bootstrap 20 (tests/_shared.py) reaches the collapse fit and the report says so
    data = json.loads((study / "report.json").read_text())
    text = (study / "report.md").read_text()
    for model in MODELS:
        if "t_c" in data[model]["fss"]:
            assert data[model]["fss"]["n_bootstrap"] == 20
            assert "errors from 20 bootstrap resamples of the runs" in text


def test_models_side_by_side_on_the_same_lengths(study):
    # both models etch the same wire lengths (same root seed); the side-by-side
    # table reads its numbers off the two summaries
    import numpy as np
    import pandas as pd

    runs = [cp.load_run(study / m / "paper" / "contacts" / "run-00000.npz") for m in MODELS]
    np.testing.assert_array_equal(runs[0].length_factors, runs[1].length_factors)
    assert [r.params.contact_model for r in runs] == list(MODELS)
    text = (study / "report.md").read_text()
    assert "The contact models side by side" in text
    for model in MODELS:
        s = pd.read_csv(study / model / "paper" / "summary.csv")
        assert f"{s['p_contact'].iloc[-1]:.3f}" in text


def test_gold_and_paper_presets_clump_identically(study):
    # Same lambda(t) (docs/model.md): the gold preset is the paper preset on the same
    # etch-time axis, so the percolation statistics agree run for run.
    import xarray as xr

    for model in MODELS:
        with xr.open_dataset(study / model / "paper" / "runs.nc") as a, \
                xr.open_dataset(study / model / "gold" / "runs.nc") as b:
            assert (a["largest"].values == b["largest"].values).all()


@pytest.mark.parametrize("argv, message", [
    (["--runs", "1"], "runs: must be an integer >= 2"),
    (["--sizes", "5,x"], "expected sizes like 16,32,64"),
    (["--sizes", "2,5"], "sizes: array sizes must be integers >= 3"),
    (["--fss-t-max", "-3"], "t_max: must lie in (0, 1e+06]"),
    (["--fss-t-max", "nan"], "t_max: must be finite"),
    (["--fss-boundary", "periodic"], "invalid choice"),
    (["--bootstrap", "1"], "n_bootstrap: must be an integer >= 2"),
    (["--contact-model", "glued"], "invalid choice"),
])
def test_bad_input(tmp_path, capsys, argv, message):
    out = tmp_path / "never"
    try:
        status = main(["paper", "--out", str(out), "--quiet", *argv])
    except SystemExit as exc:
        status = exc.code
    assert status == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


@needs_browser
def test_report_html_stands_alone_in_a_browser(study, tmp_path):
    import shutil

    text = (study / "report.html").read_text(encoding="utf-8")
    assert "src='figures/" not in text and f"condperc {cp.__version__}" in text
    moved = tmp_path / "report.html"  # away from its figures/ folder
    shutil.copy(study / "report.html", moved)
    images, loaded, console = open_in_browser(moved)
    assert images == text.count("<img ") >= 21 and loaded == images
    assert console == []


def test_fewer_runs_than_stored_needs_force(study, tmp_path, capsys, monkeypatch):
    # the fixture's study has 3 runs per ensemble; a copy of it is asked for 2
    import shutil

    import condperc.study

    out = tmp_path / "report"
    shutil.copytree(study, out)
    before = (out / "sliding" / "paper" / "summary.csv").read_bytes()
    small = ["paper", "--runs", "2", "--size", "6", "--sizes", "5,6", "--fss-runs", "2",
             "--out", str(out), "--quiet"]
    assert main(small) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "holds an experiment of 3 runs (3 finished)" in err[0]
    assert "--force" in err[0]
    assert (out / "sliding" / "paper" / "summary.csv").read_bytes() == before  # not rewritten
    # --force reaches the ensembles (recorded here instead of rewriting them all)
    seen = []

    def record(params, **kwargs):
        seen.append((kwargs["runs"], kwargs["force"]))
        raise cp.CondpercError("recorded")

    monkeypatch.setattr(condperc.study, "run_experiment", record)
    assert main([*small, "--force"]) == 2
    assert seen == [(2, True)]


@pytest.mark.parametrize("name", ["notes.txt", "report.md"])
def test_a_folder_with_the_users_own_files_is_refused(tmp_path, capsys, name):
    # the study writes only into a new folder or one of its own, never among the user's files
    out = tmp_path / "mine"
    out.mkdir()
    (out / name).write_text("the user's own file")
    assert main(["paper", "--runs", "3", "--size", "6", "--sizes", "", "--out", str(out),
                 "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert f"is not empty and is not a condperc paper-study folder (it holds {name!r})" in err
    assert sorted(p.name for p in out.iterdir()) == [name]
    assert (out / name).read_text() == "the user's own file"


def test_onset_trend_counts_the_sampling_interval_as_the_least_error():
    # Fits that land on a sample report errors of 0; the onset is only known
    # to the sample spacing (sd spacing / sqrt(12) = 0.289 for spacing 1), so
    # 10.0 and 10.3 agree (0.3 < hypot(0.289, 0.289) = 0.408) and 10 against
    # 13 is 7.3 sigma, not infinitely many.
    from condperc.study import onset_trend

    assert onset_trend({8: (10.0, 0.0), 24: (10.3, 0.0)}).startswith("t_c settles")
    assert "(7 sigma)" in onset_trend({8: (10.0, 0.0), 24: (13.0, 0.0)})
    # with half the spacing, the same difference is twice as many sigma
    assert "(15 sigma)" in onset_trend({8: (10.0, 0.0), 24: (13.0, 0.0)}, spacing=0.5)
    # an error larger than the spacing leaves that size out
    assert "left out" in onset_trend({8: (10.0, 0.1), 16: (11.0, 2.0), 24: (13.0, 0.1)})
