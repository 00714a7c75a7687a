"""Benchmarks of the circuit solvers against what a user would otherwise run.

Every comparison is made on the same network in the same run and printed
as a ratio:

* ngspice 39 (``ngspice -b`` on the deck condperc writes) against
  ``read_netlist`` + ``solve`` on the same deck, for full L x L lattices
  with bus bars;
* plain ``scipy.sparse.linalg.spsolve`` on the reduced Laplacian, written
  as a user would (build the Laplacian, keep the electrodes' component,
  spsolve), against ``condperc.circuit.solve``: a 1000 x 1000 full lattice
  and bond percolation at p = 0.6 on 700 x 700;
* G(t) at 13 etch times of a 300 x 300 history: the same user loop
  against ``conductance_history``.

condperc's times are the best of 3 runs; the alternative's are the best
of 3 when one run takes under 3 s, else one run (ngspice: one run).

Run from the repository root: ``python benchmarks/circuits.py [--quick]``
(``--quick`` skips the 200 x 200 ngspice case, 90 s or more).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

import condperc
from condperc.circuit import (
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
        write_netlist(net, deck, bias=0.1)
        t_ng, proc = _timed(subprocess.run, ["ngspice", "-b", str(deck)], capture_output=True,
                            text=True, check=True, cwd=tmp)
        parsed = read_netlist(deck).network
        solve(parsed)  # warm the JIT caches
        t_cp, sol = _timed(lambda: solve(read_netlist(deck).network, bias_voltage=0.1), repeat=3)
        t_solve, _ = _timed(solve, parsed, bias=0.1, repeat=3)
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
                ours=t_cp, ratio=t_user / t_cp,
                check=f"rel. diff {abs(sol.conductance - g_user) / g_user:.1e}")


def bench_history(size: int = 300) -> dict:
    hist = uniform_bond_history(size, size, rng=5, t_scale=13.0)
    params = condperc.preset("paper", rows=size, cols=size)
    times = np.arange(1.0, 14.0)

    def user_loop():
        return np.array([user_spsolve(build_network(hist, t, params)) for t in times])

    conductance_history(hist, times[-2:], params)  # warm the JIT caches
    t_user, g_user = _timed_cheap(user_loop)
    t_cp, g = _timed(conductance_history, hist, times, params, repeat=3)
    nz = g_user > 0
    return dict(case=f"G(t), 13 times, {size}x{size} history: user loop vs "
                     "conductance_history", other=t_user, ours=t_cp, ratio=t_user / t_cp,
                check=f"max rel. diff {np.max(np.abs(g[nz] / g_user[nz] - 1)):.1e}, "
                      f"{int(np.count_nonzero(~nz))} times G = 0")


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the 200x200 ngspice case")
    parser.add_argument("--small", action="store_true",
                        help="every case on small networks: checks the script in seconds, "
                             "measures nothing")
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
    rows.append(bench_spsolve(f"{dilute}x{dilute} at p = 0.6", build_network(hist, 0.6, params)))
    _print(rows[-1])
    rows.append(bench_history(history))
    _print(rows[-1])
    return rows


def _print(row: dict) -> None:
    print(f"{row['case']}\n    other {row['other']:9.3f} s   condperc {row['ours']:8.3f} s   "
          f"ratio {row['ratio']:7.1f}x   ({row['check']})", flush=True)


if __name__ == "__main__":
    main()
