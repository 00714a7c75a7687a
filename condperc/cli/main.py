"""Entry point of the ``condperc`` command.

Each subcommand lives in its own module ``condperc.cli.<name>`` that defines
``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``.
The library imports its heavy dependencies (matplotlib, pandas, xarray,
pint) only when they are used, so ``condperc --help`` stays fast.  Any
:class:`~condperc.CondpercError` is printed as one line on stderr with exit
status 2 (argument names in it turned into this command's flags by
:func:`as_flags`), unless ``--traceback`` is given.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import re
import sys

from .._errors import CondpercError, ParameterError
from .._version import __version__
from ._common import caused_by_interrupt

# Subcommands, in the order ``--help`` lists them.
COMMANDS = (
    "run",
    "paper",
    "audit",
    "validate",
    "netlist",
    "solve",
    "compare",
    "sweep",
    "params",
    "report",
)


def _available_commands():
    for name in COMMANDS:
        modname = f"condperc.cli.{name}"
        if importlib.util.find_spec(modname) is not None:
            yield name, importlib.import_module(modname)


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors exit with status 2 in one line."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="condperc",
        description=(
            "Conductive percolation in ordered nanowire arrays: etch-driven "
            "clumping, contact graphs and resistor networks."
        ),
    )
    parser.add_argument("--version", action="version", version=f"condperc {__version__}")
    parser.add_argument(
        "--traceback", action="store_true", help="show the full traceback of an error"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, module in _available_commands():
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run, _parser=p)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``condperc`` with ``argv`` (default: ``sys.argv[1:]``); return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        status = int(args._run(args) or 0)
        sys.stdout.flush()  # here, so that a closed pipe is met inside the try
        return status
    except BrokenPipeError:
        return _reader_gone()
    except CondpercError as exc:
        if args.traceback:
            raise
        message = as_flags(str(exc), args._parser, leading=isinstance(exc, ParameterError))
        print(f"condperc {args.command}: error: {_printable(message)}", file=sys.stderr)
        return 2
    except MemoryError as exc:  # e.g. a damaged file declaring a huge array
        if args.traceback:
            raise
        print(f"condperc {args.command}: error: out of memory "
              f"({_printable(str(exc)) or 'MemoryError'})", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        return _interrupted(args.command, exc)
    except SystemError as exc:  # Ctrl-C met inside a compiled (numba) kernel
        if not caused_by_interrupt(exc):
            raise
        return _interrupted(args.command, None)


#: ``name=value`` in a library message: an argument and the value to give it.
_ASSIGNMENT = re.compile(r"\b([a-z][a-z0-9_]*)=(True|\.\.\.|[\w.+-]+)")


def as_flags(message: str, parser: argparse.ArgumentParser, *, leading: bool = True) -> str:
    """A library message with the command's flags in place of the arguments it names.

    The library speaks of its own arguments (``runs: must be ...``, ``pass
    force=True``, ``raise with max_memory=...``), never of command-line
    flags; at the command line the same words name the flag of the same
    destination (``--runs: must be ...``, ``pass --force``, ``raise with
    --max-memory ...``).  ``leading``: also translate a leading ``name:``
    (for argument errors only, where it names an argument, not a path).
    """
    options = {a.dest: a for a in parser._actions if a.option_strings}

    def flag(action) -> str:
        long = [o for o in action.option_strings if o.startswith("--")]
        return (long or action.option_strings)[0]

    def assignment(m):
        action = options.get(m.group(1))
        if action is None:
            return m.group(0)
        if action.nargs == 0:  # a switch such as --force
            return flag(action) if m.group(2) == "True" else m.group(0)
        return f"{flag(action)} {m.group(2)}"

    if leading:
        head = re.match(r"([a-z][a-z0-9_]*):", message)
        if head and head.group(1) in options:
            message = flag(options[head.group(1)]) + message[head.end(1):]
    return _ASSIGNMENT.sub(assignment, message)


def _interrupted(command: str, exc: KeyboardInterrupt | None) -> int:
    """Ctrl-C: one line (with what the command kept, if it says) and the shell's 130."""
    detail = str(exc) if exc is not None else ""
    print(f"condperc {command}: interrupted" + (f"; {_printable(detail)}" if detail else ""),
          file=sys.stderr)
    return 130


#: Longest error message printed whole; a longer one (a 50 MB "number") is cut in the middle.
MESSAGE_LIMIT = 500


def _printable(message: str) -> str:
    """One line of plain text: control characters escaped, the middle of a long one cut.

    Errors echo what the user gave; a terminal escape sequence in it must not
    reach the terminal, and a huge value must not fill it.
    """
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in message)
    if len(text) > MESSAGE_LIMIT:
        keep = MESSAGE_LIMIT // 2 - 20
        text = f"{text[:keep]} ...[{len(text) - 2 * keep} characters]... {text[-keep:]}"
    return text


def _reader_gone() -> int:
    """The reader of stdout went away (``condperc audit | head``): stop quietly.

    stdout is pointed at /dev/null so that the interpreter's last flush at
    exit does not raise again; the status is the shell's for SIGPIPE.
    """

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout is not a file descriptor (captured)
        pass
    return 141


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
