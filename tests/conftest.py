"""Shared test configuration."""

import os

import pytest
from _shared import (
    FREE_EXPERIMENT,
    FREE_EXPERIMENT_RUNS,
    FREE_EXPERIMENT_SEED,
    PAPER_STUDY_ARGS,
    once_per_session,
)

# Figures are drawn off-screen in the tests.
os.environ.setdefault("MPLBACKEND", "Agg")
# and written as drafts (the PNG alone, at 40 dpi: condperc.plotting._style.FIGURES_ENV),
# which is most of the time of the tests that draw an experiment's figures; the tests
# of the files users get ask for them with the ``full_figures`` fixture.
os.environ.setdefault("CONDPERC_FIGURES", "draft")


@pytest.fixture
def full_figures(monkeypatch):
    """Figures written in full in this test (PNG at 200 dpi and the PDF), as users get them."""
    monkeypatch.delenv("CONDPERC_FIGURES", raising=False)


#: The doctests whose examples list the files a figure is written to (the PDF
#: beside the PNG), which only full figures have; the other examples run with
#: drafts like the tests, and show the same output either way.
FULL_FIGURE_DOCTESTS = ("condperc.plotting._style.save_figure",
                        "condperc.labdata._plot.save_figures")


def _with_full_figures(runtest):
    """``runtest`` with figures written in full, as users get them."""

    def run():
        draft = os.environ.pop("CONDPERC_FIGURES", None)
        try:
            runtest()
        finally:
            if draft is not None:
                os.environ["CONDPERC_FIGURES"] = draft

    return run


def pytest_collection_modifyitems(config, items):
    """Full figures for FULL_FIGURE_DOCTESTS; long tests first; no ``ngspice`` tests without ngspice.

    (This hook sees every item, also the doctests in ``condperc/``, which no
    fixture of this folder reaches.)  The ``ngspice`` tests are skipped except in CI.

    (A cheap check: the ngspice binary, which Debian installs with the library.)
    CI (``CI=true``, as root) installs Debian's ngspice and libngspice0-dev
    through ``make test``, so there a missing ngspice is a failure, not a skip.
    """
    from condperc.circuit import ngspice_available

    for item in items:
        if isinstance(item, pytest.DoctestItem) and item.name in FULL_FIGURE_DOCTESTS:
            item.runtest = _with_full_figures(item.runtest)
    # the long tests first (those marked slow and the modules run as one xdist group),
    # so that the two workers of ``make test`` finish together instead of one waiting
    # on a long test taken last; otherwise collection order (the sort is stable)
    items.sort(key=lambda item: not (item.get_closest_marker("slow")
                                     or item.get_closest_marker("xdist_group")))
    if os.environ.get("CI", "").lower() == "true" or ngspice_available("batch"):
        return
    skip = pytest.mark.skip(reason="ngspice is not installed (apt-get install ngspice "
                                   "libngspice0-dev)")
    for item in items:
        if "ngspice" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def paper_study(tmp_path_factory):
    """A finished paper-study report folder (``PAPER_STUDY_ARGS``); copy it before changing it.

    Written by examples/paper_study.py (``run_paper_study``, as ``condperc paper``
    calls it), once: tests/test_study.py reads the report, tests/test_examples.py what
    the example printed (``paper-study.out`` beside the folder), tests/test_faults.py
    runs ``condperc paper`` again on a copy.
    """
    import contextlib
    import importlib.util
    import io
    from pathlib import Path

    def make(folder):
        path = Path(__file__).resolve().parents[1] / "examples" / "paper_study.py"
        spec = importlib.util.spec_from_file_location("paper_study", path)
        example = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(example)
        printed = io.StringIO()
        with contextlib.redirect_stdout(printed):
            example.main([*PAPER_STUDY_ARGS, "--workers", "1", "--out", str(folder)])
        folder.with_suffix(".out").write_text(printed.getvalue(), encoding="utf-8")

    return once_per_session(tmp_path_factory, "paper-study", make)


@pytest.fixture(scope="session")
def free_experiment(tmp_path_factory):
    """``(result, folder)`` of the ``FREE_EXPERIMENT`` ensemble, with the figures users get.

    Read by tests/test_experiment.py, test_plotting.py and test_report.py, which run
    as one xdist group ("experiment"), so the worker that runs them computes it once;
    a test that changes the folder works on a copy.
    """
    import condperc as cp

    out = tmp_path_factory.mktemp("free-experiment") / "out"
    with pytest.MonkeyPatch.context() as mp:  # the files users get (full figures)
        mp.delenv("CONDPERC_FIGURES", raising=False)
        result = cp.run_experiment(cp.preset("paper", **FREE_EXPERIMENT),
                                   runs=FREE_EXPERIMENT_RUNS, rng=FREE_EXPERIMENT_SEED,
                                   out=out, figures=True)
    return result, out
