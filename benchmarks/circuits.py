"""Benchmarks of the circuit solvers against what a user would otherwise run.

Every comparison is made on the same network in the same run and printed
as a ratio:

* ngspice 39 (``ngspice -b`` on the deck condperc writes) against
  ``read_netlist`` + ``solve`` on the same deck, for full L x L lattices
  with bus bars;
* plain ``scipy.sparse.linalg.spsolve`` on the reduced Laplacian, written
  as a user would (build the Laplacian, keep the electrodes' component,
  spsolve), against ``condperc.circuit.solve``: a 1000 x 1000 full lattice
  and bond percolation at p = 0.6 on 700 x 700, the latter also for the
  first solve of a new Python process (``import condperc``, build the
  network, solve once);
* G(t) at 100 times of a 300 x 301 random bond history
  (``conductance_history``) against one solve at the last time, and each
  value against a fresh solve;
* with ``--solvers``: the sparse factorisations that install from wheels
  (qdldl, cholespy, sksparse-minimal, pypardiso, whichever are installed)
  against SuperLU and CHOLMOD on the reduced Laplacian of the 700 x 700
  network, each in its own process (two bundled CHOLMODs in one process
  crash).

condperc's times are the best of 3 runs; the alternative's are the best
of 3 when one run takes under 3 s, else one run (ngspice: one run).

Run from the repository root: ``python benchmarks/circuits.py [--quick]``
(``--quick`` skips the 200 x 200 ngspice case, 90 s or more).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

import condperc
from condperc.circuit import (
    SolverOptions,
    build_network,
    conductance_history,
    read_netlist,
    solve,
    write_netlist,
)
from condperc.circuit._bonds import lattice_bonds, uniform_bond_history


def user_spsolve(net) -> float:
    """The conductance as a user would compute it with SciPy alone."""
    n = net.n_nodes
    u, v = net.edges[:, 0], net.edges[:, 1]
    a = sp.coo_matrix((net.conductance, (u, v)), shape=(n, n))
    a = (a + a.T).tocsr()
    lap = (sp.diags(np.asarray(a.sum(axis=1)).ravel()) - a).tocsr()
    _, lab = connected_components(a, directed=False)
    if lab[net.source] != lab[net.sink]:
        return 0.0
    keep = np.flatnonzero(lab == lab[net.source])
    sub = lap[keep][:, keep]
    s = int(np.searchsorted(keep, net.source))
    k = int(np.searchsorted(keep, net.sink))
    inner = np.setdiff1d(np.arange(keep.size), [s, k])
    x = spla.spsolve(sub[inner][:, inner].tocsc(), -sub[inner][:, [s]].toarray().ravel())
    phi = np.zeros(keep.size)
    phi[s] = 1.0
    phi[inner] = x
    return float((sub @ phi)[s])


def _timed(fn, *args, repeat: int = 1, **kwargs):
    """Best wall time of ``repeat`` calls, and the result."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(*args, **kwargs)
        best = min(best, time.perf_counter() - t0)
    return best, out


def _timed_cheap(fn, *args, **kwargs):
    """Best of 3 if one call takes under 3 s, else that one call."""
    t, out = _timed(fn, *args, **kwargs)
    if t < 3.0:
        t2, out = _timed(fn, *args, repeat=2, **kwargs)
        t = min(t, t2)
    return t, out


def full_lattice(rows: int, cols: int, **overrides):
    b = lattice_bonds(rows, cols)
    hist = condperc.ContactHistory(rows, cols, condperc.Contacts(b[:, 0], b[:, 1],
                                                                 np.zeros(len(b))))
    params = condperc.preset("paper", rows=rows, cols=cols, electrode_resistance=0.0,
                             **overrides)
    return build_network(hist, 0.0, params)


def bench_ngspice(size: int) -> dict:
    net = full_lattice(size, size)
    with tempfile.TemporaryDirectory() as tmp:
        deck = Path(tmp, "lattice.cir")
        write_netlist(net, deck, bias_voltage=0.1)
        t_ng, proc = _timed(subprocess.run, ["ngspice", "-b", str(deck)], capture_output=True,
                            text=True, check=True, cwd=tmp)
        parsed = read_netlist(deck).network
        solve(parsed)  # warm the JIT caches
        t_cp, sol = _timed(lambda: solve(read_netlist(deck).network, bias_voltage=0.1), repeat=3)
        t_solve, _ = _timed(solve, parsed, bias_voltage=0.1, repeat=3)
    line = next(x for x in proc.stdout.splitlines() if "vbias#branch" in x)
    g_ng = -float(line.split()[-1]) / 0.1
    return dict(case=f"{size}x{size} lattice, bus bars: ngspice -b vs read_netlist+solve",
                other=t_ng, ours=t_cp, ratio=t_ng / t_cp,
                check=f"solve alone {t_solve:.3f} s = {t_ng / t_solve:.0f}x; "
                      f"G {sol.conductance:.6g} vs ngspice {g_ng:.6g} (6 printed digits)")


def bench_spsolve(label: str, net) -> dict:
    solve(net)  # warm the JIT caches
    t_user, g_user = _timed_cheap(user_spsolve, net)
    t_cp, sol = _timed(solve, net, repeat=3)
    return dict(case=f"{label}: spsolve (user) vs solve [{sol.method}]", other=t_user,
                ours=t_cp, ratio=t_user / t_cp, g_user=g_user,
                check=f"rel. diff {abs(sol.conductance - g_user) / g_user:.1e}")


FIRST_CALL = """
import json, sys, time
import condperc
from condperc.circuit import SolverOptions, build_network, solve
from condperc.circuit._bonds import uniform_bond_history
size, method = int(sys.argv[1]), sys.argv[2]
hist = uniform_bond_history(size, size, rng=3)
params = condperc.preset("paper", rows=size, cols=size, electrode_resistance=0.0)
net = build_network(hist, 0.6, params)
t0 = time.perf_counter()
sol = solve(net, options=SolverOptions(method=method))
print(json.dumps(dict(t=time.perf_counter() - t0, g=sol.conductance, method=sol.method)))
"""


def bench_first_call(size: int, t_user: float, g_user: float, method: str,
                     repeat: int = 3) -> dict:
    """The first solve of a new process (after import condperc) against spsolve.

    Best of ``repeat`` new processes (3, as condperc's other times are the best
    of 3 calls; ``--small`` starts one).
    """
    runs = []
    for _ in range(repeat):
        out = subprocess.run([sys.executable, "-c", FIRST_CALL, str(size), method],
                             capture_output=True, text=True, check=True)
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    r = min(runs, key=lambda x: x["t"])
    return dict(case=f"{size}x{size} at p = 0.6, first solve of a new process: spsolve (user) "
                     f"vs solve [{r['method']}]", other=t_user, ours=r["t"],
                ratio=t_user / r["t"],
                check=f"rel. diff {abs(r['g'] - g_user) / g_user:.1e}")


def bench_history(size: int = 300, n_times: int = 100) -> dict:
    hist = uniform_bond_history(size, size + 1, rng=5, t_scale=13.0)
    params = condperc.preset("paper", rows=size, cols=size + 1)
    times = np.linspace(0.0, 13.0, n_times + 1)[1:]
    last = build_network(hist, times[-1], params)
    solve(last)  # warm
    # the one solve timed before and after the history, the best of both (the load of a
    # shared machine changes over the history's seconds)
    t_last, _ = _timed(solve, last, repeat=3)
    t_cp, curve = _timed(conductance_history, hist, times=times, params=params, repeat=2)
    t_last = min(t_last, _timed(solve, last, repeat=3)[0])
    # the same last network factorised (the complete lattice at t = 13 is solved by
    # spectral PCG in one iteration, cheaper than any factorisation of the history): the
    # history's cost in factorisations of that lattice, printed beside the ratio
    factored = ""
    if importlib.util.find_spec("sksparse") is not None:
        t_chol, _ = _timed(solve, last, options=SolverOptions(method="cholmod"), repeat=3)
        factored = f"; = {t_cp / t_chol:.0f} CHOLMOD solves of that network ({t_chol:.3f} s)"
    check = times[::9]
    ref = np.array([solve(build_network(hist, t, params)).conductance for t in check])
    g = curve.conductance[::9]
    nz = ref > 0
    return dict(case=f"G(t), {n_times} times, {size}x{size + 1} history: one solve at the last "
                     "time vs conductance_history (ratio: the history's cost in solves)",
                other=t_last, ours=t_cp, ratio=t_cp / t_last,
                check=f"{curve.n_solves} systems solved, "
                      f"{int(np.count_nonzero(curve.conductance == 0))} times G = 0; max rel. "
                      f"diff vs fresh solves at {check.size} times "
                      f"{np.max(np.abs(g[nz] / ref[nz] - 1)):.1e}{factored}")


SOLVER = """
import json, sys, time
import numpy as np, scipy.sparse as sp
name = sys.argv[1]
a = sp.load_npz(sys.argv[2]).tocsc(); b = np.load(sys.argv[3])
n = a.shape[0]
def run():
    if name == "spsolve":
        import scipy.sparse.linalg as spla
        return spla.spsolve(a, b)
    if name == "splu":
        import scipy.sparse.linalg as spla
        lu = spla.splu(a, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options=dict(SymmetricMode=True))
        return lu.solve(b)
    if name == "cholmod":
        from sksparse.cholmod import analyze
        f = analyze(a, ordering_method="amd"); f.cholesky_inplace(a); return f(b)
    if name == "qdldl":
        import qdldl
        return qdldl.Solver(sp.triu(a, format="csc"), upper=True).solve(b)
    if name == "cholespy":
        import cholespy
        s = cholespy.CholeskySolverD(n, a.indptr.astype(np.int32), a.indices.astype(np.int32),
                                     a.data.copy(), cholespy.MatrixType.CSC)
        x = np.zeros(n); s.solve(b.copy(), x); return x
    if name == "sksparse-minimal":
        from sksparse_minimal import SparseCholesky
        return SparseCholesky(a).solve_A(b)
    if name == "pardiso":
        import pypardiso
        return pypardiso.PyPardisoSolver(mtype=2).solve(sp.triu(a, format="csr"), b)
t0 = time.perf_counter(); x = run(); t1 = time.perf_counter(); x = run(); t2 = time.perf_counter()
res = float(np.linalg.norm(a @ x - b) / np.linalg.norm(b))
print(json.dumps(dict(first=t1 - t0, second=t2 - t1, residual=res)))
"""

_MODULE = {"cholmod": "sksparse", "qdldl": "qdldl", "cholespy": "cholespy",
           "sksparse-minimal": "sksparse_minimal", "pardiso": "pypardiso"}


def bench_solvers(net) -> list[dict]:
    """Each factorisation on the reduced Laplacian of ``net``, each in a new process."""

    from condperc.circuit._kirchhoff import _assemble, _reduce

    r = _reduce(net)
    n, s, k = net.n_nodes, net.source, net.sink
    ur, vr, gr = r["reduced"]
    touched = np.zeros(n, dtype=bool)
    touched[ur] = touched[vr] = True
    touched[[s, k]] = False
    idx = np.flatnonzero(touched)
    local = np.full(n, -1, dtype=np.int64)
    local[idx] = np.arange(idx.size)
    pk = np.zeros(n)
    pk[s] = 1.0
    indptr, indices, data, b = _assemble(idx.size, local[ur], local[vr], gr, pk[ur], pk[vr])
    a = sp.csc_matrix((data, indices, indptr), shape=(idx.size, idx.size))
    a.sort_indices()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        sp.save_npz(Path(tmp, "a.npz"), a)
        np.save(Path(tmp, "b.npy"), b)
        base = None
        for name in ("spsolve", "splu", "cholmod", "qdldl", "cholespy", "sksparse-minimal",
                     "pardiso"):
            if name in _MODULE and importlib.util.find_spec(_MODULE[name]) is None:
                continue
            out = subprocess.run([sys.executable, "-c", SOLVER, name, str(Path(tmp, "a.npz")),
                                  str(Path(tmp, "b.npy"))], capture_output=True, text=True)
            if out.returncode != 0:
                print(f"    {name}: failed ({out.stderr.strip().splitlines()[-1:]})")
                continue
            res = json.loads(out.stdout.strip().splitlines()[-1])
            t = min(res["first"], res["second"])
            base = t if name == "spsolve" else base
            rows.append(dict(case=f"reduced Laplacian, {idx.size} unknowns: spsolve vs {name} "
                                  f"(first call {res['first']:.3f} s)",
                             other=base, ours=t, ratio=base / t,
                             check=f"relative residual {res['residual']:.1e}"))
            _print(rows[-1])
    return rows


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the 200x200 ngspice case")
    parser.add_argument("--small", action="store_true",
                        help="every case on small networks: checks the script in seconds, "
                             "measures nothing")
    parser.add_argument("--solvers", action="store_true",
                        help="also compare the sparse factorisations on the 700x700 case")
    args = parser.parse_args(argv)
    ng_sizes = (10,) if args.small else (100,) if args.quick else (100, 200)
    full, dilute, history = (40, 40, 30) if args.small else (1000, 700, 300)
    rows = []
    if shutil.which("ngspice"):
        for size in ng_sizes:
            rows.append(bench_ngspice(size))
            _print(rows[-1])
    rows.append(bench_spsolve(f"{full}x{full} full lattice, bus bars", full_lattice(full, full)))
    _print(rows[-1])
    hist = uniform_bond_history(dilute, dilute, rng=3)
    params = condperc.preset("paper", rows=dilute, cols=dilute, electrode_resistance=0.0)
    net = build_network(hist, 0.6, params)
    rows.append(bench_spsolve(f"{dilute}x{dilute} at p = 0.6", net))
    _print(rows[-1])
    t_user, g_user = rows[-1]["other"], rows[-1]["g_user"]
    for method in ("auto", "qdldl"):  # qdldl: the factorisation without scikit-sparse
        rows.append(bench_first_call(dilute, t_user, g_user, method,
                                     repeat=1 if args.small else 3))
        _print(rows[-1])
    if args.solvers:
        rows += bench_solvers(net)
    rows.append(bench_history(history, 20 if args.small else 100))
    _print(rows[-1])
    return rows


def _print(row: dict) -> None:
    print(f"{row['case']}\n    other {row['other']:9.3f} s   condperc {row['ours']:8.3f} s   "
          f"ratio {row['ratio']:7.1f}x   ({row['check']})", flush=True)


if __name__ == "__main__":
    main()
