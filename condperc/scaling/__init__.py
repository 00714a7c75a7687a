"""Fits and scaling analysis of percolation statistics.

Onset of spanning
    :func:`fit_onset` returning :class:`OnsetFit`: the paper's fit of
    P = a (t - t_c)^x near the onset.
Critical exponents the paper's way
    :func:`fit_beta` (P ∝ (p - p_c)^β) and :func:`fit_gamma`
    (``S ∝ |p - p_c|^(-γ)``) returning :class:`ExponentFit`.
Scaling relations (the paper's Eq. 14)
    :func:`scaling_relations` returning :class:`ScalingRelations`
    (Δ = β + γ, α = 2 - 2β - γ, ν = (2 - α)/d, δ = Δ/β).
Finite-size scaling
    :func:`fit_collapse` returning :class:`CollapseFit` (p_c and ν from the
    collapse of crossing-probability curves of several sizes, bootstrap
    errors); :func:`fit_power_law` returning :class:`PowerLawFit` (the
    size dependence of a statistic at p_c, e.g. β/ν and γ/ν).

Every fit raises :class:`~condperc.IllPosedFitError` instead of returning
numbers when the data cannot determine it (too few points, no onset in
range).
"""

from ._exponents import ExponentFit, PowerLawFit, fit_beta, fit_gamma, fit_power_law
from ._fss import CollapseFit, fit_collapse
from ._onset import OnsetFit, fit_onset
from ._relations import ScalingRelations, scaling_relations

__all__ = [
    "CollapseFit",
    "ExponentFit",
    "OnsetFit",
    "PowerLawFit",
    "ScalingRelations",
    "fit_beta",
    "fit_collapse",
    "fit_gamma",
    "fit_onset",
    "fit_power_law",
    "scaling_relations",
]
