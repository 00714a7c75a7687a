"""Write the example decks in netlists/ and their expected values.

Two kinds of deck: three from random bond histories (every lattice bond
gets a formation time uniform in [0, t_scale]), whose contact graphs are
known exactly and cheap to regenerate, and two from a simulated etch (the
mechanics, paper preset, a 12 x 12 array with a free boundary, seed 6) at
the first etch time it conducts (t = 12, one thin path) and late in the
etch (t = 26).  Run from the repository root:

    python examples/make_netlists.py [OUTDIR]

Writes ``array5x5_t3.cir``, ``paper20x20_t13.cir``, ``etch10x10_tran.cir``,
``etch12x12_free_t12.cir``, ``etch12x12_free_t26.cir`` and
``expected.json`` (conductance, source current and bias of each .op deck
from the Kirchhoff solver, and I(t) = bias G(t) of the transient deck at
its snapshot times).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

import condperc
from condperc._params import atomic_write_text
from condperc.circuit import (
    build_network,
    conductance_history,
    solve,
    write_netlist,
    write_transient_netlist,
)
from condperc.circuit._bonds import uniform_bond_history


def _op_deck(history, t: float, params, path: Path, title: str) -> dict:
    """Write the .op deck of ``history`` at ``t``; its Kirchhoff values."""
    net = build_network(history, t, params)
    write_netlist(net, path, bias_voltage=params.bias_voltage, title=title)
    sol = solve(net, bias_voltage=params.bias_voltage)
    return dict(conductance_S=sol.conductance, current_A=sol.current, voltage_V=sol.voltage)


def main(outdir: str | Path = "netlists") -> dict:
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    expected: dict = {}
    decks = [
        # name, rows, cols, t, t_scale, seed
        ("array5x5_t3.cir", 5, 5, 3.0, 5.0, 11),
        ("paper20x20_t13.cir", 20, 20, 13.0, 20.0, 12),
    ]
    for name, rows, cols, t, t_scale, seed in decks:
        params = condperc.preset("paper", rows=rows, cols=cols, wire_resistance=False)
        history = uniform_bond_history(rows, cols, rng=seed, t_scale=t_scale)
        expected[name] = _op_deck(history, t, params, out / name,
                                  f"condperc example: {rows} x {cols} array at etch time "
                                  f"t = {t:g} (random bond history, seed {seed})")
    # a simulated etch: the first time it conducts, and late in the etch
    params = condperc.preset("paper", rows=12, cols=12, boundary="free", t_max=26.0,
                             wire_resistance=False)
    run = condperc.simulate_etch(params, rng=6)
    for t in (12.0, 26.0):
        name = f"etch12x12_free_t{t:g}.cir"
        expected[name] = _op_deck(run, t, params, out / name,
                                  f"condperc example: simulated etch of a 12 x 12 array "
                                  f"(paper preset, free boundary, seed 6) at etch time "
                                  f"t = {t:g}")
    params = condperc.preset("paper", rows=10, cols=10, wire_resistance=False)
    history = uniform_bond_history(10, 10, rng=13, t_scale=13.0)
    times = np.arange(1.0, 14.0)
    name = "etch10x10_tran.cir"
    write_transient_netlist(history, out / name, params, times=times,
                            title="condperc example: transient etch of a 10 x 10 array "
                                  "(random bond history, seed 13)")
    g = conductance_history(history, times=times, params=params).conductance
    expected[name] = dict(times=times.tolist(), current_A=(params.bias_voltage * g).tolist(),
                          voltage_V=params.bias_voltage)
    atomic_write_text(out / "expected.json", json.dumps(expected, indent=2) + "\n")
    return expected


if __name__ == "__main__":
    main(*sys.argv[1:])
