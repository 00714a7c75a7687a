"""``condperc solve FILE``: solve a SPICE resistor deck."""

from __future__ import annotations

import json
import math

from .._errors import CondpercError
from ..circuit import read_netlist, solve_netlist

HELP = "solve a SPICE resistor deck: conductance, source current and voltage"


def add_arguments(parser) -> None:
    parser.add_argument("file", help="SPICE deck: R, one DC V source, DC I sources, .op, .end")
    parser.add_argument("--backend", choices=("kirchhoff", "ngspice"), default="kirchhoff",
                        help="condperc's sparse solver (default) or ngspice")
    parser.add_argument("--ngspice-mode", choices=("shared", "batch"), default="shared",
                        help="ngspice through PySpice's shared library or 'ngspice -b'")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args) -> int:
    deck = read_netlist(args.file)
    sol = solve_netlist(deck, backend=args.backend, ngspice_mode=args.ngspice_mode)
    out = {"conductance_S": sol.conductance, "current_A": sol.current,
           "voltage_V": sol.voltage, "backend": sol.backend, "method": sol.method,
           "source": deck.source_name}
    for key in ("conductance_S", "current_A", "voltage_V"):
        if not math.isfinite(out[key]):  # JSON has no NaN or Infinity; nor has a measurement
            raise CondpercError(f"{key} is {out[key]!r}: outside the float64 range "
                                "(about 1.8e308); scale the deck's voltage or resistances")
    if args.json:
        print(json.dumps(out, allow_nan=False))
    else:
        for key in ("conductance_S", "current_A", "voltage_V"):
            print(f"{key:14s} {out[key]!r}")
        print(f"{'backend':14s} {sol.backend} ({sol.method})")
    return 0
