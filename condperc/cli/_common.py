"""Arguments shared by several subcommands."""

from __future__ import annotations

from .._errors import ParameterError


def add_param_arguments(parser) -> None:
    """``--preset``, ``--config`` and ``--set key=value`` (repeatable)."""
    g = parser.add_argument_group("parameters")
    g.add_argument("--preset", default=None, help="preset: paper (default) or gold")
    g.add_argument("--config", metavar="FILE.toml", default=None,
                   help="parameter file (keys of condperc.Params; strings may carry units)")
    g.add_argument("--set", dest="overrides", metavar="KEY=VALUE", action="append",
                   default=[], help='override one parameter, e.g. --set radius="25 nm"')


def parse_overrides(items: list[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ParameterError(f"--set: expected KEY=VALUE, got {item!r}")
        if key in out:
            raise ParameterError(f"--set: {key} given twice")
        out[key] = value.strip()
    return out


def params_from_args(args):
    """The :class:`~condperc.Params` that ``--preset``, ``--config`` and ``--set`` describe."""
    from .._params import load_params, preset

    overrides = parse_overrides(args.overrides)
    if args.config:
        if args.preset:
            raise ParameterError("--preset: give either --preset or --config, not both "
                                 "(a config file may name its preset)")
        base = load_params(args.config)
        return base.replace(**overrides) if overrides else base
    return preset(args.preset or "paper", **overrides)


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    import argparse

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def non_negative_int(text: str) -> int:
    import argparse

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {value}")
    return value
