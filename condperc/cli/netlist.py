"""``condperc netlist``: write the SPICE deck of a saved etch run.

``RUN_FILE`` is a run saved with :meth:`EtchRun.save`, or an experiment
folder written by ``condperc run`` together with ``--run K``; in the
latter case the experiment's parameters and run K's contact-resistance
draws are used, so solving the deck gives the conductance stored in
``runs.nc``.
"""

from __future__ import annotations

import math
from pathlib import Path

from .._errors import CondpercError
from .._io import atomic_write_text
from .._params import preset
from .._record import open_result_run
from ..circuit import build_network, layout_decks, write_netlist, write_transient_netlist
from ..mechanics import load_run
from ._common import non_empty_path

HELP = "write the SPICE deck of a saved etch run or of run K of an experiment folder"


def add_arguments(parser) -> None:
    parser.add_argument("run_file", metavar="RUN_FILE|DIR",
                        help="a run saved by condperc, or an experiment folder (with --run)")
    parser.add_argument("--run", type=int, default=None, metavar="K",
                        help="run index within an experiment folder")
    parser.add_argument("--t", type=float, default=None, help="etch time of the .op deck")
    parser.add_argument("-o", "--output", type=non_empty_path, required=True, help="deck to write")
    parser.add_argument("--transient", action="store_true",
                        help="one .tran deck of the whole etch, contacts as switches")
    parser.add_argument("--bias", type=float, default=None,
                        help="bias voltage (default: the run's bias_voltage)")


def run(args) -> int:
    if not args.transient and args.t is None:
        raise CondpercError("--t: an etch time is needed (or give --transient)")
    if args.t is not None and not math.isfinite(args.t):
        raise CondpercError(f"--t: must be finite, got {args.t}")
    if args.bias is not None and (not math.isfinite(args.bias) or args.bias == 0):
        raise CondpercError(f"--bias: must be finite and non-zero, got {args.bias}")
    rng = None
    if Path(args.run_file).is_dir():
        if args.run is None:
            raise CondpercError("--run: give the run index K of the experiment folder")
        history, params, rng = open_result_run(args.run_file, args.run)
    else:
        if args.run is not None:
            raise CondpercError("--run: only with an experiment folder")

        history = load_run(args.run_file)
        params = getattr(history, "params", None)
    if params is None:

        params = preset("paper")
    if args.t is not None and not 0 <= args.t <= params.t_max:
        raise CondpercError(f"--t: must lie in [0, t_max = {params.t_max:g}] of the run, "
                            f"got {args.t!r}")
    bias = args.bias if args.bias is not None else params.bias_voltage
    if args.transient:
        if params.electrodes != "edges":
            raise CondpercError(f"--transient: transient decks use the bus bars; the run's "
                                f"electrodes are {params.electrodes!r} (write .op decks with --t)")
        path = write_transient_netlist(history, args.output, params, bias_voltage=bias, rng=rng)
        print(f"wrote {path}: transient deck of {len(history.contacts)} contacts")
    elif params.electrodes != "edges":

        # one deck per current configuration, each with its sense nodes
        out = Path(args.output)
        for suffix, text in layout_decks(history, args.t, params, rng=rng, bias_voltage=bias):
            path = out.with_name(out.stem + suffix + out.suffix)
            atomic_write_text(path, text)
            print(f"wrote {path}: {params.electrodes} deck at t = {args.t!r}")
    else:
        net = build_network(history, args.t, params, rng=rng)
        path = write_netlist(net, args.output, bias_voltage=bias,
                             title=f"condperc: {history.rows} x {history.cols} array "
                                   f"at etch time t = {args.t!r}")
        print(f"wrote {path}: {net.n_resistors} resistors at t = {args.t!r}")
    return 0
