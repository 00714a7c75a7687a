"""Validation on uncorrelated bond percolation, where the answers are exact.

Random bond histories on ``L x (L+1)`` arrays (L rows, L+1 columns),
crossed left to right along the long side, for several L: the crossing
probability is exactly 1/2 at p = 1/2 for every L (self-duality), the
curves collapse with p_c = 1/2 and ν = 4/3, and at p_c the strength of the
spanning cluster falls as L^(-β/ν) and the mean size grows as L^(γ/ν),
with β = 5/36 and γ = 43/18.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np
from tqdm.auto import tqdm

from .._errors import CondpercError
from ..scaling import fit_collapse, fit_power_law
from ._history import history_stats
from ._random import random_bond_history

__all__ = ["EXACT_2D", "BondPercolationValidation", "validate_bond_percolation"]

#: Exact 2D bond-percolation values (square lattice); see docs/references.md.
EXACT_2D = {
    "p_c": 0.5,  # Sykes & Essam 1964; Kesten 1980
    "crossing_at_pc": 0.5,  # L x (L+1), self-duality (Bollobás & Riordan 2006)
    "nu": 4 / 3,  # den Nijs 1979; Nienhuis 1982
    "beta": 5 / 36,
    "gamma": 43 / 18,
    "beta_over_nu": 5 / 48,
    "gamma_over_nu": 43 / 24,
}


@dataclass(frozen=True)
class BondPercolationValidation:
    """Result of :func:`validate_bond_percolation`.

    Attributes
    ----------
    sizes : tuple of int
        The L of the ``L x (L+1)`` arrays.
    samples : int
        Independent histories per size.
    p : tuple of ndarray
        Bond fractions sampled for each size, ``1/2 + u L^(-3/4)``.
    crossing : tuple of ndarray
        Crossing probability at each p, per size.
    crossing_at_pc, crossing_at_pc_err : float
        Crossing probability at p = 1/2 pooled over all sizes (exactly 1/2
        for each), and its binomial standard error.
    crossing_at_pc_by_size : tuple of float
    p_c, p_c_err, nu, nu_err : float
        From the data collapse (:func:`condperc.scaling.fit_collapse`),
        bootstrap errors.
    collapse_chi2_per_dof : float
    strength_at_pc, strength_at_pc_err : tuple of float
        Mean strength at p = 1/2 per size and its standard error.
    mean_size_at_pc, mean_size_at_pc_err : tuple of float
        Mean S at p = 1/2 per size and its standard error.
    beta_over_nu, beta_over_nu_err : float
        From a power law ``a L^(-β/ν)`` fitted to the strength at p_c (its
        effective exponent shows no drift at these sizes).
    gamma_over_nu, gamma_over_nu_err : float
        From ``a L^(γ/ν) (1 + b/L^ω)`` fitted to the mean size at p_c,
        with the leading correction to scaling of exponent ω =
        ``correction`` (1 by default: the analytic and free-boundary
        corrections of finite arrays); a pure power law if ``correction``
        is None.  The effective exponent of S drifts up towards 43/24 with
        L (about 1.59, 1.71, 1.70, 1.75 between successive doublings from
        L = 8 to 128), so a pure power law reads γ/ν a few % low.
    gamma_over_nu_uncorrected, gamma_over_nu_uncorrected_err : float
        The pure power-law fit, for comparison.
    correction : float or None
        The ω used.
    beta, beta_err, gamma, gamma_err : float
        ``beta_over_nu * nu`` and ``gamma_over_nu * nu`` with the measured ν
        (errors propagated, taken as independent).
    seconds : float
        Wall time of the run.
    exact : dict
        The exact values the estimates are compared with.

    See Also
    --------
    validate_bond_percolation : Makes one.

    Examples
    --------
    >>> import condperc as cp
    >>> v = cp.percolation.validate_bond_percolation((6, 8, 10, 12), 40, rng=1, n_bootstrap=10)
    >>> v.sizes
    (6, 8, 10, 12)
    """

    sizes: tuple
    samples: int
    p: tuple
    crossing: tuple
    crossing_at_pc: float
    crossing_at_pc_err: float
    crossing_at_pc_by_size: tuple
    p_c: float
    p_c_err: float
    nu: float
    nu_err: float
    collapse_chi2_per_dof: float
    strength_at_pc: tuple
    strength_at_pc_err: tuple
    mean_size_at_pc: tuple
    mean_size_at_pc_err: tuple
    beta_over_nu: float
    beta_over_nu_err: float
    gamma_over_nu: float
    gamma_over_nu_err: float
    gamma_over_nu_uncorrected: float
    gamma_over_nu_uncorrected_err: float
    correction: float | None
    beta: float
    beta_err: float
    gamma: float
    gamma_err: float
    seconds: float
    exact: dict = field(default_factory=lambda: dict(EXACT_2D))

    def __repr__(self) -> str:
        """One line: the sizes, samples and the headline estimates."""
        return (f"BondPercolationValidation(L = {', '.join(map(str, self.sizes))}, "
                f"{self.samples} samples, p_c = {self.p_c:.4f} ± {self.p_c_err:.2g}, "
                f"nu = {self.nu:.3g} ± {self.nu_err:.2g})")

    def deviations(self) -> dict:
        """(estimate - exact) / error for every estimated quantity."""
        out = {}
        for key, exact in self.exact.items():
            est, err = getattr(self, key), getattr(self, f"{key}_err")
            out[key] = (est - exact) / err if err > 0 else math.inf
        return out

    def to_dict(self) -> dict:
        """JSON-ready summary (plain floats and lists)."""
        keys = [
            "p_c",
            "p_c_err",
            "nu",
            "nu_err",
            "crossing_at_pc",
            "crossing_at_pc_err",
            "beta_over_nu",
            "beta_over_nu_err",
            "gamma_over_nu",
            "gamma_over_nu_err",
            "gamma_over_nu_uncorrected",
            "gamma_over_nu_uncorrected_err",
            "correction",
            "beta",
            "beta_err",
            "gamma",
            "gamma_err",
            "collapse_chi2_per_dof",
            "samples",
            "seconds",
        ]
        d = {k: getattr(self, k) for k in keys}
        d["sizes"] = list(self.sizes)
        for k in (
            "crossing_at_pc_by_size",
            "strength_at_pc",
            "strength_at_pc_err",
            "mean_size_at_pc",
            "mean_size_at_pc_err",
        ):
            d[k] = [float(v) for v in getattr(self, k)]
        d["exact"] = dict(self.exact)
        d["deviation_sigma"] = self.deviations()
        return d


def validate_bond_percolation(
    sizes=(16, 32, 64, 128, 256),
    samples: int = 1000,
    *,
    rng=None,
    n_points: int = 21,
    n_bootstrap: int = 200,
    correction: float | None = 1.0,
    progress: bool = False,
) -> BondPercolationValidation:
    """Run the percolation pipeline on bond percolation and estimate p_c, ν, β, γ.

    Parameters
    ----------
    sizes : sequence of int, optional
        The L of the ``L x (L+1)`` arrays (at least 3 distinct, each >= 2).
    samples : int, optional
        Independent random bond histories per size.
    rng : seed or numpy.random.Generator, optional
        Keyword only.  Each size draws from its own stream, seeded by a
        root entropy from ``rng`` and L, so the samples of one size do not
        depend on which other sizes are run.
    n_points : int, optional
        Bond fractions per size, ``p = 1/2 + u L^(-3/4)`` with u evenly in
        [-1, 1] (odd, so that p = 1/2 is one of them).
    n_bootstrap : int, optional
        Bootstrap resamples for the collapse errors.
    correction : float or None, optional
        Exponent ω of the correction to scaling in the fit of the mean
        size against L (needs 4 sizes or more to leave a degree of
        freedom); None for a pure power law.
    progress : bool, optional
        Show a tqdm progress bar on stderr.

    Returns
    -------
    BondPercolationValidation

    Raises
    ------
    CondpercError
        If ``sizes``, ``samples`` or ``n_points`` is invalid.
    IllPosedFitError
        If the fits cannot be made (too few samples for a collapse).

    Notes
    -----
    Every history goes through the public pipeline:
    :func:`random_bond_history` then :func:`history_stats` at the
    ``n_points`` bond fractions.  Cost O(samples · Σ L²).

    See Also
    --------
    random_bond_history, history_stats : The pipeline it runs.
    condperc.scaling.fit_collapse : The finite-size scaling fit.

    Examples
    --------
    Small arrays and few samples (a real validation takes minutes):
    >>> import condperc as cp
    >>> v = cp.percolation.validate_bond_percolation((6, 8, 10, 12), 40, rng=1, n_bootstrap=10)
    >>> 0.3 < v.p_c < 0.7
    True
    """

    sizes = _check_sizes(sizes)
    for name, v, lo in (("samples", samples, 2), ("n_points", n_points, 5)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            raise CondpercError(f"{name}: must be an integer >= {lo}, got {v!r}")
    if n_points % 2 == 0:
        raise CondpercError(f"n_points: must be odd so that p = 1/2 is sampled, got {n_points}")
    gen = np.random.default_rng(rng)
    root = int(gen.integers(2**63))
    start = time.perf_counter()
    mid = n_points // 2
    u = np.linspace(-1.0, 1.0, n_points)
    grids, crossings, strength, mean_size = [], [], [], []
    bar = tqdm(
        total=samples * sum(L * L for L in sizes),
        disable=not progress,
        file=sys.stderr,
        unit="site",
        unit_scale=True,
        desc="bond percolation",
    )
    with bar:
        for L in sizes:
            p = 0.5 + u * L**-0.75
            p[mid] = 0.5
            stream = np.random.default_rng([root, L])
            spans = np.empty((samples, n_points), bool)
            s_pc = np.empty(samples)
            m_pc = np.empty(samples)
            for k in range(samples):
                st = history_stats(random_bond_history(L, L + 1, rng=stream, times=p))
                spans[k] = st.spans
                s_pc[k] = st.strength[mid]
                m_pc[k] = st.mean_size[mid]
                bar.update(L * L)
            grids.append(p)
            crossings.append(spans)
            strength.append(s_pc)
            mean_size.append(m_pc)
    collapse = fit_collapse(sizes, grids, crossings, n_bootstrap=n_bootstrap, rng=gen)
    at_pc = np.array([c[:, mid].mean() for c in crossings])
    pooled = float(np.mean([c[:, mid] for c in crossings]))
    n_total = samples * len(sizes)
    L = np.array(sizes, dtype=float)

    def mean_sem(xs):
        m = np.array([x.mean() for x in xs])
        e = np.array([x.std(ddof=1) / math.sqrt(x.size) for x in xs])
        return m, e

    s_m, s_e = mean_sem(strength)
    m_m, m_e = mean_sem(mean_size)
    fb = fit_power_law(L, s_m, sigma=s_e)
    fg0 = fit_power_law(L, m_m, sigma=m_e)
    fg = fg0 if correction is None else fit_power_law(L, m_m, sigma=m_e, correction=correction)
    b_nu, b_nu_err = -fb.exponent, fb.exponent_err
    g_nu, g_nu_err = fg.exponent, fg.exponent_err
    nu, nu_err = collapse.nu, collapse.nu_err
    return BondPercolationValidation(
        sizes=tuple(sizes),
        samples=int(samples),
        p=tuple(grids),
        crossing=tuple(c.mean(axis=0) for c in crossings),
        crossing_at_pc=pooled,
        crossing_at_pc_err=math.sqrt(max(pooled * (1 - pooled), 1e-12) / n_total),
        crossing_at_pc_by_size=tuple(float(x) for x in at_pc),
        p_c=collapse.p_c,
        p_c_err=collapse.p_c_err,
        nu=nu,
        nu_err=nu_err,
        collapse_chi2_per_dof=collapse.chi2_per_dof,
        strength_at_pc=tuple(float(x) for x in s_m),
        strength_at_pc_err=tuple(float(x) for x in s_e),
        mean_size_at_pc=tuple(float(x) for x in m_m),
        mean_size_at_pc_err=tuple(float(x) for x in m_e),
        beta_over_nu=b_nu,
        beta_over_nu_err=b_nu_err,
        gamma_over_nu=g_nu,
        gamma_over_nu_err=g_nu_err,
        gamma_over_nu_uncorrected=fg0.exponent,
        gamma_over_nu_uncorrected_err=fg0.exponent_err,
        correction=None if correction is None else float(correction),
        beta=b_nu * nu,
        beta_err=math.hypot(b_nu_err * nu, b_nu * nu_err),
        gamma=g_nu * nu,
        gamma_err=math.hypot(g_nu_err * nu, g_nu * nu_err),
        seconds=time.perf_counter() - start,
    )


def _check_sizes(sizes) -> list[int]:
    try:
        seq = list(sizes)
    except TypeError:
        raise CondpercError(f"sizes: must be a sequence of integers, got {sizes!r}") from None
    out = []
    for v in seq:
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 2:
            raise CondpercError(f"sizes: each L must be an integer >= 2, got {v!r}")
        out.append(int(v))
    if len(set(out)) < 3:
        raise CondpercError(f"sizes: need at least 3 distinct sizes, got {out}")
    return sorted(set(out))
