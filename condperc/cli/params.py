"""``condperc params``: every parameter with its value, SI unit, range and meaning.

Below the table come the lengths the parameters imply: the pitch, the pair
snap-in length L*, the lattice instability length L_lat, and the etch time
t at which the longest (s_k = 1) and the shortest (s_k = 1 - length_spread)
wire reach them; with an etch rate, the same in seconds.  ``--toml`` prints
the complete parameter set as a file that ``--config`` reads back.
"""

from __future__ import annotations

import dataclasses
import math
import sys

import tomli_w

from .._params import _range_text
from ..circuit import contact_resistance_quantiles, wire_resistivity
from ..conduction import adhesive_contact
from ..units import format_si
from ._common import add_param_arguments, params_from_args

HELP = "list every parameter (value, SI unit, range, meaning) and the lengths they imply"

#: Fields counted in the model's etch-time units (1 unit = v0 of exposed wire).
ETCH_TIME_FIELDS = ("t_max", "dt", "contact_time_resolution")


def add_arguments(parser):
    add_param_arguments(parser)
    parser.add_argument("--toml", action="store_true",
                        help="print the complete parameter set as TOML (for --config)")


# Units printed with an engineering prefix ("20 nm", "78 GPa"); others as "1e-20 J".
_PREFIXED = ("m", "Pa", "ohm", "V")


def _value(value, unit: str) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value
    if isinstance(value, int):
        return str(value)
    if unit in _PREFIXED:
        return format_si(value, unit, digits=4)
    return f"{value:.6g} {unit}".strip()


def _seconds(value: float) -> str:
    return f"{value:.4g} s"


def parameter_rows(params) -> list[tuple[str, str, str, str, str]]:
    """(name, value, SI unit, range, meaning) for every field of ``params``."""

    v0_nm = params.v0 * 1e9
    rows = []
    for f in dataclasses.fields(params):
        m = f.metadata
        value = getattr(params, f.name)
        unit = m["unit"] or "-"
        text = _value(value, m["unit"])
        if f.name in ETCH_TIME_FIELDS:
            unit = "t"
            text += f" t = {value * v0_nm:.4g} nm"
        if f.name == "etch_rate":
            text = "0 (unset)" if value == 0 else f"{value * 1e9:.4g} nm/s"
        rows.append((f.name, text, unit, _range_text(m), m["doc"]))
    return rows


def derived_rows(params) -> list[tuple[str, str]]:
    """The lengths the parameters imply, and when the etch reaches them."""

    v0 = params.v0
    shortest = 1.0 - params.length_spread
    sec = v0 / params.etch_rate if params.etch_rate > 0 else None

    def when(length: float) -> str:
        longest_t, shortest_t = length / v0, length / (v0 * shortest)
        text = f"longest wire at t = {longest_t:.4g}"
        if sec is not None:
            text += f" ({_seconds(longest_t * sec)})"
        text += f", shortest at t = {shortest_t:.4g}"
        if sec is not None:
            text += f" ({_seconds(shortest_t * sec)})"
        return text

    lstar = params.pair_snap_in_length
    llat = params.lattice_instability_length
    rows = [
        ("etch-time unit", f"1 t = v0 = {format_si(v0, 'm', digits=4)} of exposed wire (longest "
                           f"wire; the shortest gets {shortest:g} of it)"
         + (f" = {_seconds(sec)} at {params.etch_rate * 1e9:.4g} nm/s"
            if sec is not None else "; no etch_rate, so no seconds")),
        ("pitch 2R + d", format_si(params.pitch, "m", digits=4)),
        ("L* (pair snap-in)", f"{format_si(lstar, 'm', digits=4)}: {when(lstar)}"),
        ("L_lat (lattice instability)", f"{format_si(llat, 'm', digits=4)}: {when(llat)}"),
        ("exposed at t_max", f"{format_si(params.t_max * v0, 'm', digits=4)} (longest wire)"
         + (f", t_max = {_seconds(params.t_max * sec)}" if sec is not None else "")),
    ]
    return rows


def _electrical_rows(params) -> list[tuple[str, str]]:
    """The per-contact resistance distribution and the wires' resistance."""

    q05, q50, q95 = contact_resistance_quantiles(params)
    if params.junction == "physical":

        c = adhesive_contact(params)
        text = (f"{format_si(q50, 'ohm', digits=4)} every contact ({c.regime}, Tabor mu = "
                f"{c.tabor:.3g}, a = {format_si(c.contact_radius, 'm', digits=3)}, l/a = "
                f"{c.knudsen:.3g}; Sharvin {format_si(c.sharvin, 'ohm', digits=3)}, Maxwell "
                f"{format_si(c.maxwell, 'ohm', digits=3)})")
    elif q05 == q95:
        text = f"{format_si(q50, 'ohm', digits=4)} every contact ({params.contact_resistance_model})"
    else:
        text = (f"median {format_si(q50, 'ohm', digits=4)}, 5-95 % {format_si(q05, 'ohm', digits=3)} to "
                f"{format_si(q95, 'ohm', digits=3)} ({params.contact_resistance_model})")
    rows = [("contact resistance", text)]
    rho = wire_resistivity(params)
    per_length = rho / (math.pi * params.radius**2)
    wire = (f"rho = {rho * 1e8:.4g} uOhm cm ({params.size_effect}); "
            f"{format_si(per_length * 1e-9, 'ohm', digits=3)} per nm of exposed length")
    if not params.wire_resistance:
        wire += "; off (wire_resistance = false)"
    rows.append(("edge-wire resistance", wire))
    return rows


def format_table(params) -> str:
    rows = parameter_rows(params)
    widths = [max(len(r[k]) for r in rows) for k in range(4)]
    head = ("parameter", "value", "SI unit", "range")
    widths = [max(w, len(h)) for w, h in zip(widths, head, strict=True)]
    line = "  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)) + "  meaning"
    out = [line, "-" * len(line)]
    for r in rows:
        out.append("  ".join(c.ljust(w) for c, w in zip(r[:4], widths, strict=True))
                   + "  " + r[4])
    out.append("")
    out.append("electrical:")
    electrical = _electrical_rows(params)
    width = max(len(n) for n, _ in electrical)
    out += [f"  {n.ljust(width)}  {v}" for n, v in electrical]
    out.append("t is the etch time in the model's units: 1 t exposes v0 of the longest wire.")
    out.append("derived:")
    name_w = max(len(n) for n, _ in derived_rows(params))
    out += [f"  {n.ljust(name_w)}  {v}" for n, v in derived_rows(params)]
    return "\n".join(out)


def run(args) -> int:
    params = params_from_args(args)
    if args.toml:

        print("# condperc parameters: the complete set, every value in SI (etch time in\n"
              "# the model's units).  Read back with condperc.load_params or --config.")
        print(tomli_w.dumps(params.to_dict()), end="")
    else:
        print(format_table(params))
    sys.stdout.flush()
    return 0
