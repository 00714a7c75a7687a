"""The scaling relations between critical exponents (the paper's Eq. 14)."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from .._errors import CondpercError

__all__ = ["ScalingRelations", "scaling_relations"]


@dataclass(frozen=True)
class ScalingRelations:
    """Exponents implied by β and γ through the scaling relations.

    Attributes
    ----------
    beta, gamma : float
        The inputs.
    gap : float
        The gap exponent Δ = β + γ (= βδ).
    alpha : float
        α = 2 − 2β − γ (Rushbrooke, as an equality).
    nu : float
        ν = (2 − α) / d (hyperscaling).
    delta : float
        δ = Δ / β.
    d : int
        Dimension.
    beta_err, gamma_err, gap_err, alpha_err, nu_err, delta_err : float
        Standard errors, propagated to first order from independent
        errors of β and γ (zero when none were given).

    See Also
    --------
    scaling_relations : Makes one.

    Examples
    --------
    The paper's β and γ give (rounded) its Δ = 2.7, α = −2.8, ν = 2.4:

    >>> from condperc.scaling import scaling_relations
    >>> r = scaling_relations(2.1, 0.57)
    >>> round(r.gap, 2), round(r.alpha, 2), round(r.nu, 3)
    (2.67, -2.77, 2.385)
    """

    beta: float
    gamma: float
    gap: float
    alpha: float
    nu: float
    delta: float
    d: int
    beta_err: float = 0.0
    gamma_err: float = 0.0
    gap_err: float = 0.0
    alpha_err: float = 0.0
    nu_err: float = 0.0
    delta_err: float = 0.0

    def __repr__(self) -> str:
        """One line: β, γ and the four exponents they give."""
        return (f"ScalingRelations(beta = {self.beta:.4g}, gamma = {self.gamma:.4g}: "
                f"Delta = {self.gap:.4g}, alpha = {self.alpha:.4g}, nu = {self.nu:.4g}, "
                f"delta = {self.delta:.4g})")


def scaling_relations(
    beta: float, gamma: float, *, beta_err: float = 0.0, gamma_err: float = 0.0, d: int = 2
) -> ScalingRelations:
    """Δ, α, ν and δ from β and γ, as in the paper's Eq. 14.

    Parameters
    ----------
    beta, gamma : float
        Order-parameter and susceptibility (mean-size) exponents.
    beta_err, gamma_err : float, optional
        Their standard errors (taken as independent).
    d : int, optional
        Dimension (2 for the arrays).

    Returns
    -------
    ScalingRelations

    Raises
    ------
    CondpercError
        If an input is not finite, ``beta`` is 0 (δ undefined), an error is
        negative or ``d`` is not a positive integer.

    Notes
    -----
    Δ = β + γ, α = 2 − 2β − γ, ν = (2 − α)/d = (2β + γ)/d, δ = Δ/β.  With
    2D percolation's β = 5/36 and γ = 43/18 they give Δ = 91/36,
    α = −2/3, ν = 4/3, δ = 91/5; with the paper's β = 2.1, γ = 0.57 they
    give its Δ = 2.7, α = −2.8, ν = 2.4, δ = 1.3.

    Examples
    --------
    >>> from condperc.scaling import scaling_relations
    >>> r = scaling_relations(5 / 36, 43 / 18)
    >>> round(r.alpha, 12), round(r.nu, 12), round(r.delta, 12)
    (-0.666666666667, 1.333333333333, 18.2)

    See Also
    --------
    fit_beta, fit_gamma : Where β and γ come from.
    condperc.audit.paper_audit : Sets the paper's values beside these.
    """
    for name, v in (
        ("beta", beta),
        ("gamma", gamma),
        ("beta_err", beta_err),
        ("gamma_err", gamma_err),
    ):
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
            raise CondpercError(f"{name}: must be a finite number, got {v!r}")
    if beta_err < 0 or gamma_err < 0:
        raise CondpercError("beta_err, gamma_err: must be non-negative")
    if beta == 0:
        raise CondpercError("beta: must be non-zero (δ = Δ/β)")
    if isinstance(d, bool) or not isinstance(d, numbers.Integral) or d < 1:
        raise CondpercError(f"d: must be a positive integer, got {d!r}")
    b, g, sb, sg = float(beta), float(gamma), float(beta_err), float(gamma_err)
    gap = b + g
    alpha = 2.0 - 2.0 * b - g
    return ScalingRelations(
        beta=b,
        gamma=g,
        gap=gap,
        alpha=alpha,
        nu=(2.0 - alpha) / d,
        delta=gap / b,
        d=int(d),
        beta_err=sb,
        gamma_err=sg,
        gap_err=math.hypot(sb, sg),
        alpha_err=math.hypot(2 * sb, sg),
        nu_err=math.hypot(2 * sb, sg) / d,
        # δ = 1 + γ/β
        delta_err=math.hypot(sg / b, g * sb / b**2),
    )
