"""``condperc audit``: the paper's arithmetic beside the recomputed values."""

from __future__ import annotations

import json

HELP = "print the source paper's numbers beside the values its formulas give"


def add_arguments(parser):
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def format_table(rows) -> str:
    from ..units import format_si

    def fmt(v, unit):
        if v is None:
            return "-"
        return format_si(v, unit, 3) if unit else f"{v:.3g}"

    head = f"{'quantity':58s} {'paper':>11s} {'correct':>11s}  note"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r.quantity:58s} {fmt(r.paper, r.unit):>11s} "
                     f"{fmt(r.recomputed, r.unit):>11s}  {r.note}")
    return "\n".join(lines)


def run(args) -> int:
    from ..audit import audit_dict, paper_audit

    if args.json:
        print(json.dumps(audit_dict(), indent=2))
    else:
        print("Silverberg 2008 (arXiv:0810.3048): printed values against its own formulas\n")
        print(format_table(paper_audit()))
    return 0
