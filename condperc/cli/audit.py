"""``condperc audit``: the paper's arithmetic beside the recomputed values."""

from __future__ import annotations

import json

from ..audit import audit_dict, audit_table

HELP = "print the source paper's numbers beside the values its formulas give"


def add_arguments(parser):
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args) -> int:
    if args.json:
        print(json.dumps(audit_dict(), indent=2))
    else:
        print("Silverberg 2008 (arXiv:0810.3048): printed values against its own formulas\n")
        print(audit_table())
    return 0
