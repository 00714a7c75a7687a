"""Arguments shared by several subcommands."""

from __future__ import annotations

import argparse
import math
import os
import stat

import numpy as np

from .._errors import InputFileError, ParameterError
from .._params import load_params
from ..experiment._budget import parse_bytes
from ..experiment._sweep import point_params
from ..mechanics import MechanicsOptions


def add_param_arguments(parser) -> None:
    """``--preset``, ``--config`` and ``--set key=value`` (repeatable)."""
    g = parser.add_argument_group("parameters")
    g.add_argument("--preset", default=None, help="preset: paper (default) or gold")
    g.add_argument("--config", metavar="FILE.toml", default=None,
                   help="parameter file (keys of condperc.Params; strings may carry units)")
    g.add_argument("--set", dest="overrides", metavar="KEY=VALUE", action="append",
                   default=[], help='override one parameter, e.g. --set radius="25 nm"')


def add_mechanics_argument(parser) -> None:
    """``--mechanics key=value`` (repeatable): a field of MechanicsOptions."""
    parser.add_argument("--mechanics", dest="mechanics", metavar="KEY=VALUE", action="append",
                        default=[], help="a solver option of the relaxation (a field of "
                                         "condperc.mechanics.MechanicsOptions), e.g. "
                                         "--mechanics sliding_trust=0.25")


def mechanics_options_from_args(args):
    """The :class:`~condperc.mechanics.MechanicsOptions` that ``--mechanics`` describes."""
    fields = split_assignments(args.mechanics, flag="--mechanics")
    try:
        return MechanicsOptions.from_dict(fields)
    except ParameterError as exc:
        raise ParameterError(f"--mechanics {exc}") from None


def split_assignments(items: list[str], what: str = "KEY=VALUE",
                      flag: str = "--set") -> dict[str, str]:
    """``["k=v", ...]`` -> ``{"k": "v"}``; a malformed or repeated key is a ParameterError."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ParameterError(f"{flag}: expected {what}, got {item!r}")
        if key in out:
            raise ParameterError(f"{flag}: {key} given twice")
        out[key] = value.strip()
    return out


def parse_overrides(items: list[str]) -> dict[str, str]:
    return split_assignments(items)


def params_from_args(args):
    """The :class:`~condperc.Params` that ``--preset``, ``--config`` and ``--set`` describe."""

    return point_params(base_from_args(args), parse_overrides(args.overrides))


def base_from_args(args):
    """What ``--preset`` or ``--config`` names: a preset name, or the file's :class:`Params`.

    ``run`` and ``sweep`` build their parameters from it with
    :func:`condperc.experiment._sweep.point_params`, so a sweep point is
    what ``run`` builds from the same preset and settings.
    """

    if args.config:
        if args.preset:
            raise ParameterError("--preset: give either --preset or --config, not both "
                                 "(a config file may name its preset)")
        _check_config_file(args.config)
        return load_params(args.config)
    return args.preset or "paper"


#: Largest parameter file read (a complete one is about 2 kB).
MAX_CONFIG_BYTES = 1 << 20


def _check_config_file(path: str) -> None:
    """Refuse a --config that is not a regular file of reasonable size (``/dev/zero``)."""

    try:
        info = os.stat(path)
    except FileNotFoundError:
        return  # load_params says "no such parameter file"
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if not stat.S_ISREG(info.st_mode):
        raise InputFileError(f"{path}: not a regular file (a parameter file is TOML text)")
    if info.st_size > MAX_CONFIG_BYTES:
        raise InputFileError(f"{path}: {info.st_size} bytes; a parameter file is a few kB "
                             f"(limit {MAX_CONFIG_BYTES} bytes)")


def _int_at_least(minimum: int, name: str):
    """An argparse type: an integer >= ``minimum``."""

    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a {name} integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected a {name} integer, got {value}")
        return value

    convert.__name__ = f"{name.replace('-', '_')}_int"
    return convert


def non_empty_path(text: str) -> str:
    """An argparse type: a non-empty path (``--out ""`` is refused before any work)."""

    if not text.strip():
        raise argparse.ArgumentTypeError(f"expected a path, got {text!r}")
    if "\0" in text:
        raise argparse.ArgumentTypeError("expected a path, got one with a NUL byte")
    return text


def memory_size(text: str) -> float:
    """An argparse type: a memory size such as ``16GiB`` or ``500MB``, in bytes."""

    try:
        return parse_bytes(text)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(str(exc).partition(": ")[2]) from None


#: Most snapshot times ``--times`` may ask for (each is a relaxation and a circuit solve).
MAX_TIMES = 100_000


def etch_times(text: str):
    """An argparse type: snapshot etch times, ``1,2,5.5`` or ``start:stop:step`` or both.

    ``start:stop:step`` is start, start + step, ... up to and including stop
    (to 1e-9 of a step).  The items are merged, sorted, and equal times kept
    once.  Returns a float64 array.
    """

    def number(item: str) -> float:
        try:
            value = float(item)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected etch times like 1,2,5.5 or 0.25:26:0.25, got {item.strip()[:40]!r}"
            ) from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"expected finite etch times, got {item.strip()!r}")
        return value

    parts, count = [], 0
    for item in text.split(","):
        if not item.strip():
            continue
        fields = item.split(":")
        if len(fields) == 1:
            parts.append(np.array([number(item)]))
            count += 1
            continue
        if len(fields) != 3:
            raise argparse.ArgumentTypeError(f"expected start:stop:step, got {item.strip()!r}")
        start, stop, step = (number(f) for f in fields)
        if step <= 0 or stop < start:
            raise argparse.ArgumentTypeError(
                f"start:stop:step needs step > 0 and stop >= start, got {item.strip()!r}")
        n = math.floor((stop - start) / step + 1e-9) + 1
        count += n
        if count > MAX_TIMES:
            raise argparse.ArgumentTypeError(f"more than {MAX_TIMES} etch times in {text[:60]!r}")
        parts.append(start + step * np.arange(n))
    if not parts:
        raise argparse.ArgumentTypeError("expected at least one etch time")
    times = np.unique(np.round(np.concatenate(parts), 12))
    if times[0] <= 0:
        raise argparse.ArgumentTypeError(
            f"etch times must be > 0 (t = 0 is the unetched array), got {times[0]:g}")
    return times


positive_int = _int_at_least(1, "positive")
non_negative_int = _int_at_least(0, "non-negative")


def caused_by_interrupt(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt is in the cause or context chain of ``exc``.

    Ctrl-C inside a compiled (numba) kernel surfaces as a SystemError whose
    context is the KeyboardInterrupt.
    """
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False
