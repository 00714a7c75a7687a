"""The source paper's arithmetic, recomputed.

Silverberg (2008) quotes a handful of numbers that can be checked by hand:
the tip force between two wires, the deflection it causes, the Young's
modulus of gold, and the scaling relations between its fitted exponents.
:func:`paper_audit` recomputes each one from the formulas in
:mod:`condperc.physics` and sets it beside the paper's value, so that the
differences are shown rather than hidden.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import physics
from ._params import preset
from .units import format_si

__all__ = ["AuditRow", "audit_dict", "audit_table", "paper_audit"]

# The paper's printed values (arXiv:0810.3048, Sec. 2 and Sec. 4).
PAPER_TIP_FORCE = 44e-12          # N, "44 pN"
PAPER_DEFLECTION = 19e-9          # m, "19 nm"
PAPER_YOUNGS_MODULUS = 7.8e7      # Pa, as printed
PAPER_LENGTH = 500e-9             # m, the length used for the force estimate
PAPER_EXPONENTS = dict(beta=2.1, gamma=0.57, Delta=2.7, alpha=-2.8, nu=2.4, delta=1.3)
EXACT_2D_EXPONENTS = dict(beta=5 / 36, gamma=43 / 18, Delta=91 / 36, alpha=-2 / 3, nu=4 / 3,
                          delta=91 / 5)


@dataclass(frozen=True)
class AuditRow:
    """One audited quantity: the paper's value beside the recomputed one.

    Attributes
    ----------
    key : str
        Short name, the key of :func:`audit_dict`.
    quantity : str
        What is audited, in words.
    paper : float or None
        The paper's printed value (SI), if it prints one.
    recomputed : float
        The value its formulas and constants give (SI).
    unit : str
        SI unit of both (``""``: dimensionless).
    note : str
        What the difference is due to.

    See Also
    --------
    paper_audit : The rows.

    Examples
    --------
    >>> from condperc.audit import paper_audit
    >>> row = paper_audit()[0]
    >>> row.key, row.unit
    ('tip_force', 'N')
    """

    key: str
    quantity: str
    paper: float | None
    recomputed: float
    unit: str
    note: str

    @property
    def ratio(self) -> float | None:
        """``paper / recomputed``, or None where the paper gives no value."""
        if self.paper is None or self.recomputed == 0:
            return None
        return self.paper / self.recomputed


def paper_audit() -> list[AuditRow]:
    """Recompute the paper's numbers; one :class:`AuditRow` per quantity.

    Examples
    --------
    >>> rows = {r.key: r for r in paper_audit()}
    >>> round(rows["tip_force"].recomputed * 1e12, 2)
    4.42

    Returns
    -------
    list of AuditRow
        Tip force, deflection, Young's modulus, Hamaker constant, snap-in
        length and the exponents of the scaling relations.

    Raises
    ------
    ParameterError
        Never with the built-in presets (it builds :func:`condperc.preset`).

    See Also
    --------
    audit_table : The rows as text (``condperc audit``).
    audit_dict : The same as one dictionary.
    """
    p = preset("paper")
    g = preset("gold")
    r, d, a = p.radius, p.wall_gap, p.hamaker
    e_au = g.youngs_modulus
    force = float(physics.tip_force(d, PAPER_LENGTH, r, a))
    force_1e19 = float(physics.tip_force(d, PAPER_LENGTH, r, 1e-19))
    force_gold = float(physics.tip_force(d, PAPER_LENGTH, r, g.hamaker))
    defl = float(physics.cantilever_deflection(force, PAPER_LENGTH, r, p.youngs_modulus))
    defl_44 = float(physics.cantilever_deflection(PAPER_TIP_FORCE, PAPER_LENGTH, r,
                                                  p.youngs_modulus))
    defl_e = float(physics.cantilever_deflection(force, PAPER_LENGTH, r, e_au))
    defl_gold = float(physics.cantilever_deflection(force_gold, PAPER_LENGTH, r, e_au))
    snap = dict(
        paper=p.pair_snap_in_length,
        corrected_modulus=float(physics.pair_snap_in_length(r, d, e_au, a)),
        gold=g.pair_snap_in_length,
    )
    pe = PAPER_EXPONENTS
    rows = [
        AuditRow("tip_force", "tip force, A = 1e-20 J, L = 500 nm, R = 20 nm, d = 10 nm",
                 PAPER_TIP_FORCE, force, "N",
                 "paper Eq. 6 gives 4.42 pN; 44 pN is what A = 1e-19 J gives"),
        AuditRow("tip_force_A1e-19", "tip force with A = 1e-19 J", None, force_1e19, "N",
                 "reproduces the printed 44 pN"),
        AuditRow("deflection", "tip deflection F L^3 / (3 E I), E = 7.8e7 Pa", PAPER_DEFLECTION,
                 defl, "m", "with F = 4.42 pN: the paper's 19 nm used the correct force"),
        AuditRow("deflection_F44pN", "tip deflection with the printed F = 44 pN", None, defl_44,
                 "m", "inconsistent with the printed 19 nm"),
        AuditRow("youngs_modulus", "Young's modulus of Au", PAPER_YOUNGS_MODULUS, e_au, "Pa",
                 "a GPa/MPa slip of 1000x; bulk Au is 78-79 GPa"),
        AuditRow("deflection_corrected_E", "tip deflection, F = 4.42 pN, E = 78 GPa", None,
                 defl_e, "m", "1000x smaller: clumping needs longer wires"),
        AuditRow("deflection_gold", "tip deflection, A = 2.5e-19 J, E = 78 GPa", None,
                 defl_gold, "m", "gold preset (Au-water-Au Hamaker constant)"),
        AuditRow("snap_in_length", "pair snap-in length L*, paper constants", None,
                 snap["paper"], "m", "L*^4 = 3 E I g_s^3.5 / (5 C), g_s = 5 d / 7"),
        AuditRow("snap_in_length_corrected_E", "pair snap-in length, E = 78 GPa, A = 1e-20 J",
                 None, snap["corrected_modulus"], "m", ""),
        AuditRow("snap_in_length_gold", "pair snap-in length, gold preset", None, snap["gold"],
                 "m", "E = 78 GPa, A = 2.5e-19 J"),
        AuditRow("lattice_instability_length", "uniform-lattice instability length, paper",
                 None, p.lattice_instability_length, "m", "1.13 L*: columns pair up"),
        AuditRow("Delta", "gap exponent Delta = beta + gamma from the paper's fits", pe["Delta"],
                 pe["beta"] + pe["gamma"], "", "paper's Eq. 14 arithmetic is consistent"),
        AuditRow("alpha", "alpha = 2 - 2 beta - gamma", pe["alpha"],
                 2 - 2 * pe["beta"] - pe["gamma"], "", ""),
        AuditRow("nu", "nu = (2 - alpha) / d, d = 2", pe["nu"],
                 (2 - (2 - 2 * pe["beta"] - pe["gamma"])) / 2, "", ""),
        AuditRow("delta", "delta = Delta / beta", pe["delta"],
                 (pe["beta"] + pe["gamma"]) / pe["beta"], "", ""),
    ]
    for name in ("beta", "gamma", "Delta", "alpha", "nu", "delta"):
        rows.append(AuditRow(f"exact_{name}", f"{name}: paper's fit vs exact 2D percolation",
                             pe[name], EXACT_2D_EXPONENTS[name], "",
                             "reparametrising p(t) cannot change exponents"))
    return rows


def audit_dict() -> dict[str, float | None]:
    """The audit as a flat JSON-ready dict.

    Keys: ``<key>`` (recomputed, SI, with the unit as suffix for dimensioned
    quantities, e.g. ``tip_force_N``) and ``paper_<key>`` where the paper
    prints a value.

    Returns
    -------
    dict of str to float or None
        The values, JSON-ready (``condperc audit --json``).

    Raises
    ------
    ParameterError
        Never with the built-in presets.

    See Also
    --------
    paper_audit : The rows it flattens.

    Examples
    --------
    >>> from condperc.audit import audit_dict
    >>> d = audit_dict()
    >>> round(d["tip_force_N"] * 1e12, 2), d["paper_tip_force_N"]
    (4.42, 4.4e-11)
    """
    out: dict[str, float | None] = {}
    for row in paper_audit():
        suffix = f"_{row.unit}" if row.unit else ""
        out[f"{row.key}{suffix}"] = row.recomputed
        if row.paper is not None:
            out[f"paper_{row.key}{suffix}"] = row.paper
    return out


def audit_table(rows=None) -> str:
    """The audit as a plain-text table: quantity, the paper's value, the correct one, a note.

    Parameters
    ----------
    rows : list of AuditRow, optional
        The rows to show; default :func:`paper_audit`.

    Returns
    -------
    str
        A header line, a rule, and one line per row, values in SI with
        their unit prefix (``-`` where the paper gives no value).

    Raises
    ------
    AttributeError
        If a row is not an :class:`AuditRow`.

    See Also
    --------
    paper_audit : The rows.
    audit_dict : The same values as one dictionary.

    Examples
    --------
    >>> from condperc.audit import audit_table
    >>> print(audit_table().splitlines()[0].split())
    ['quantity', 'paper', 'correct', 'note']
    """
    def fmt(v, unit):
        if v is None:
            return "-"
        return format_si(v, unit, digits=3) if unit else f"{v:.3g}"

    head = f"{'quantity':58s} {'paper':>11s} {'correct':>11s}  note"
    lines = [head, "-" * len(head)]
    for r in paper_audit() if rows is None else rows:
        lines.append(f"{r.quantity:58s} {fmt(r.paper, r.unit):>11s} "
                     f"{fmt(r.recomputed, r.unit):>11s}  {r.note}")
    return "\n".join(lines)
