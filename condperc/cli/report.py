"""``condperc report DIR``: one self-contained HTML page for an experiment folder."""

from __future__ import annotations

from ..plotting import write_report

HELP = "write DIR/report.html: figures inline, summary, parameters, version and seed"


def add_arguments(parser):
    parser.add_argument("folder", metavar="DIR", help="output folder of condperc run")
    parser.add_argument("--out", default=None, help="the HTML file (default DIR/report.html)")
    parser.add_argument("--redraw", action="store_true",
                        help="draw the figures again even when DIR/figures has them")


def run(args) -> int:
    path = write_report(args.folder, out=args.out, redraw=args.redraw)
    print(f"report: {path}")
    return 0
