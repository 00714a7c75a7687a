"""Write the example decks in netlists/ and their expected values.

For now the decks come from random bond histories (every lattice bond gets
a formation time uniform in [0, t_scale]); once the mechanics lands, the
same decks are regenerated from simulated etches.  Run from the repository
root:

    python examples/make_netlists.py [OUTDIR]

Writes ``array5x5_t3.cir``, ``paper20x20_t13.cir``, ``etch10x10_tran.cir``
and ``expected.json`` (conductance, source current and bias of each .op
deck from the Kirchhoff solver, and I(t) = bias G(t) of the transient deck
at its snapshot times).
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
        params = condperc.preset("paper", rows=rows, cols=cols)
        history = uniform_bond_history(rows, cols, rng=seed, t_scale=t_scale)
        net = build_network(history, t, params)
        write_netlist(net, out / name, bias=params.bias_voltage,
                      title=f"condperc example: {rows} x {cols} array at etch time t = {t:g} "
                            f"(random bond history, seed {seed})")
        sol = solve(net, bias=params.bias_voltage)
        expected[name] = dict(conductance_S=sol.conductance, current_A=sol.current,
                              voltage_V=sol.voltage)
    params = condperc.preset("paper", rows=10, cols=10)
    history = uniform_bond_history(10, 10, rng=13, t_scale=13.0)
    times = np.arange(1.0, 14.0)
    name = "etch10x10_tran.cir"
    write_transient_netlist(history, out / name, params, times=times,
                            title="condperc example: transient etch of a 10 x 10 array "
                                  "(random bond history, seed 13)")
    g = conductance_history(history, times, params)
    expected[name] = dict(times=times.tolist(), current_A=(params.bias_voltage * g).tolist(),
                          voltage_V=params.bias_voltage)
    atomic_write_text(out / "expected.json", json.dumps(expected, indent=2) + "\n")
    return expected


if __name__ == "__main__":
    main(*sys.argv[1:])
