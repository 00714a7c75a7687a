"""Expensive results computed once per test session and shared by the tests that read them."""

from __future__ import annotations

import fcntl
import os

#: The small paper study that tests/test_study.py, test_faults.py and
#: test_examples.py read: ``condperc paper`` with these arguments, both models;
#: 20 bootstrap resamples, as no test reads the collapse errors' values; the
#: finite-size ensembles etched to t = 16, not 30: the welded model's collapse
#: is still fitted (t_c = 13.0 from 5 x 5 and 6 x 6), the sliding model's is
#: refused for too few crossing points at both t_max, and the study costs
#: 15 % less.
PAPER_STUDY_ARGS = ("--runs", "3", "--size", "6", "--sizes", "5,6", "--fss-runs", "3",
                    "--fss-t-max", "16", "--bootstrap", "20")

#: The experiment that tests/test_experiment.py and tests/test_plotting.py read
#: (the ``free_experiment`` fixture of tests/conftest.py): a small free-boundary
#: array that spans within the etch (measured with seed 3: P_span is 0 to t = 9,
#: 0.25 at t = 10 and 1 from t = 11 on; the runs span at t = 9.95, 10.35, 10.85
#: and later), so both sides of every invariant are exercised; wire
#: resistance off: with it G(t) may fall as the edge wires lengthen, and
#: test_experiment's monotonicity test is about the contacts.
FREE_EXPERIMENT = dict(rows=8, cols=5, boundary="free", t_max=16.0, wire_resistance=False)
FREE_EXPERIMENT_RUNS, FREE_EXPERIMENT_SEED = 4, 3


def once_per_session(tmp_path_factory, name, make):
    """``make(folder)`` run once per test session, even across xdist workers; the folder.

    The xdist workers share the parent of their base temporary folders; the
    first worker to ask builds ``name`` there under an ``flock``, the others
    wait and read it.  ``make`` must leave the folder complete or raise.
    """
    base = tmp_path_factory.getbasetemp()
    root = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    folder = root / name
    done = root / f"{name}.done"
    with open(root / f"{name}.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            make(folder)
            done.touch()
    return folder
