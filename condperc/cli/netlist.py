"""``condperc netlist RUN_FILE``: write the SPICE deck of a saved etch run."""

from __future__ import annotations

HELP = "write the SPICE deck of a saved etch run (.op at one time, or one .tran deck)"


def add_arguments(parser) -> None:
    parser.add_argument("run_file", metavar="RUN_FILE", help="a run saved by condperc")
    parser.add_argument("--t", type=float, default=None, help="etch time of the .op deck")
    parser.add_argument("-o", "--output", required=True, help="deck to write")
    parser.add_argument("--transient", action="store_true",
                        help="one .tran deck of the whole etch, contacts as switches")
    parser.add_argument("--bias", type=float, default=None,
                        help="bias voltage (default: the run's bias_voltage)")


def _load_run(path):
    import condperc

    load_run = getattr(condperc, "load_run", None)
    if load_run is None:
        from .._errors import BackendUnavailableError

        raise BackendUnavailableError("reading run files needs condperc.load_run "
                                      "(the mechanics), which this install lacks")
    return load_run(path)


def run(args) -> int:
    import math

    from .._errors import CondpercError
    from ..circuit import build_network, write_netlist, write_transient_netlist

    if not args.transient and args.t is None:
        raise CondpercError("--t: an etch time is needed (or give --transient)")
    if args.t is not None and not math.isfinite(args.t):
        raise CondpercError(f"--t: must be finite, got {args.t}")
    history = _load_run(args.run_file)
    params = getattr(history, "params", None)
    if params is None:
        from .._params import preset

        params = preset("paper")
    bias = args.bias if args.bias is not None else params.bias_voltage
    if args.transient:
        path = write_transient_netlist(history, args.output, params, bias=bias)
        print(f"wrote {path}: transient deck of {len(history.contacts)} contacts")
    else:
        net = build_network(history, args.t, params)
        path = write_netlist(net, args.output, bias=bias,
                             title=f"condperc: {history.rows} x {history.cols} array "
                                   f"at etch time t = {args.t!r}")
        print(f"wrote {path}: {net.n_resistors} resistors at t = {args.t!r}")
    return 0
