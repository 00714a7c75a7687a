"""The scripts in benchmarks/ (and examples/make_netlists.py) run on small inputs.

The README and BENCHMARKS.md quote these scripts; a script that no longer
runs makes those figures unrepeatable.  Each one is run as a user would,
in a fresh process in an empty folder, with its smallest settings (which
check the script, not its timings).  The other examples are run by
tests/test_examples.py and tests/test_labdata_example.py.
"""

from __future__ import annotations

import ast
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import condperc as cp

ROOT = Path(__file__).resolve().parents[1]


def run_script(path: str, *args: str, cwd: Path) -> str:
    proc = subprocess.run([sys.executable, str(ROOT / path), *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"{path} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}"
    return proc.stdout


# -- examples ------------------------------------------------------------------

@pytest.mark.slow
def test_make_netlists_reproduces_the_random_bond_decks(tmp_path):
    run_script("examples/make_netlists.py", str(tmp_path / "decks"), cwd=tmp_path)
    stored = json.loads((ROOT / "netlists" / "expected.json").read_text())
    made = json.loads((tmp_path / "decks" / "expected.json").read_text())
    assert set(made) == set(stored)
    # decks of seeded random bond histories are byte-identical to the shipped
    # ones (the simulated-etch decks depend on the machine's round-off through
    # the snap cascades, so only their presence is checked)
    for name in ("array5x5_t3.cir", "paper20x20_t13.cir", "etch10x10_tran.cir"):
        assert (tmp_path / "decks" / name).read_bytes() == (ROOT / "netlists" / name).read_bytes()
        # solved again here: equal to round-off (the solver path depends on whether
        # CHOLMOD is installed, as in test_netlist.py)
        for key, value in stored[name].items():
            assert made[name][key] == pytest.approx(value, rel=1e-12)
    for name in ("etch12x12_free_t12.cir", "etch12x12_free_t26.cir"):
        assert (tmp_path / "decks" / name).stat().st_size > 0


# -- benchmarks ----------------------------------------------------------------

@pytest.mark.slow
def test_mechanics_benchmark(tmp_path):
    out = run_script("benchmarks/mechanics.py", "--sizes", "6", "--compare-up-to", "6",
                     "--timed", "1e-3", cwd=tmp_path)
    header, row = out.strip().splitlines()[-2:]
    assert "LU/CG" in header and "timed/dt" in header and "sliding/welded" in header
    fields = row.split()
    # size, seed, wall, iter/step, us/wire/step, contacts, LU wall, LU/CG, timed, timed/dt,
    # sliding, sliding/welded
    assert fields[0] == "6x6" and len(fields) == 12
    assert all(float(x) > 0 for x in fields[2:5] + fields[6:])


@pytest.mark.slow
def test_memory_benchmark_saves_the_run(tmp_path):
    out = run_script("benchmarks/memory.py", "--size", "6", "--circuit-only", "6",
                     "--save", "saved", "--checkpoint", "ckpt", cwd=tmp_path)
    assert not list((tmp_path / "ckpt").iterdir())  # a finished etch leaves no checkpoint
    etch = ast.literal_eval(re.search(r"etch 6x6: (\{.*\})", out).group(1))
    assert etch["peak_rss_MB"] > 0 and etch["mechanics_s"] > 0
    run = cp.load_run(tmp_path / "saved" / "etch-6.npz")
    assert len(run.contacts) == etch["contacts"] > 0
    assert run.contacts.t_on[0] == etch["first_contact"]
    rand = ast.literal_eval(re.search(r"G\(t\) of a random 6x6 history: (\{.*\})",
                                      out).group(1))
    # its bonds form uniformly over [0, 13) (circuit._bonds): by t = 13 the
    # lattice is complete and conducts
    assert rand["G_last_S"] > 0


def test_percolation_benchmark(tmp_path):
    out = run_script("benchmarks/percolation.py", "--size", "20", "--times", "3", "--repeat",
                     "1", cwd=tmp_path)
    assert "results identical" in out


@pytest.mark.slow
def test_circuits_benchmark(tmp_path):
    out = run_script("benchmarks/circuits.py", "--small", cwd=tmp_path)
    assert "40x40 full lattice" in out and "G(t), 20 times, 30x31 history" in out
    assert "first solve of a new process" in out
    if shutil.which("ngspice"):
        # full 10 x 10 lattice with bus bars: G = g rows / (cols - 1) = 0.01 * 10 / 9
        assert "G 0.0111111 vs ngspice 0.0111111" in out
    diffs = [float(x) for x in re.findall(r"rel\. diff ([0-9.e+-]+)", out)]
    assert diffs and max(diffs) < 1e-9


@pytest.mark.slow
def test_labdata_benchmark(tmp_path):
    out = run_script("benchmarks/bench_labdata.py", "--small", cwd=tmp_path)
    assert "labdata.fit" in out and "curve_fit" in out


@pytest.mark.slow
def test_experiment_benchmark(tmp_path):
    out = run_script("benchmarks/experiment.py", "--runs", "2", "--size", "6", "--points", "2",
                     "--sweep-runs", "1", "--sweep-size", "4", cwd=tmp_path)
    assert "6x6 paper preset, 2 runs serial" in out
    assert "2 workers" in out and "speed-up" in out


@pytest.mark.parametrize("path", sorted(p.relative_to(ROOT).as_posix() for p in
                                        [*ROOT.glob("examples/*.py"),
                                         *ROOT.glob("benchmarks/*.py")]))
def test_every_script_is_covered(path):
    # a new script gets a test here (or in test_examples.py / test_labdata_example.py)
    covered = {"examples/fit_lab_curve.py", "examples/virtual_etch_experiment.py",
               "examples/paper_study.py", "examples/make_netlists.py",
               "examples/sheet_conductance_fss.py", "examples/spanning_times.py",
               "benchmarks/mechanics.py", "benchmarks/memory.py", "benchmarks/percolation.py",
               "benchmarks/circuits.py", "benchmarks/bench_labdata.py",
               "benchmarks/experiment.py"}
    assert path in covered
