"""The conductance exponent of random bond percolation, for validation.

At the bond percolation threshold p_c = 1/2 of the square lattice, the
conductance between bus bars on opposite sides of an ``L x (L+1)`` array of
unit resistors falls as ``G(L) ∝ L^(-t/nu)`` with ``t/nu = 0.9826(8)``
(Grassberger, Physica A 262, 251 (1999); docs/references.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from .._errors import CondpercError, IllPosedFitError
from .._params import preset
from ..percolation import random_bond_history
from ._kirchhoff import kirchhoff_solve
from ._network import build_network

__all__ = ["GRASSBERGER_T_OVER_NU", "ConductanceExponent", "conductance_exponent"]

#: t/nu of 2D random resistor networks, Grassberger 1999: 0.9826(8).
GRASSBERGER_T_OVER_NU = (0.9826, 0.0008)


@dataclass(frozen=True, eq=False)
class ConductanceExponent:
    """Result of :func:`conductance_exponent`.

    Attributes
    ----------
    t_over_nu, t_over_nu_err : float
        Fitted exponent and its one-sigma error (from the fit's covariance).
    sizes : ndarray of int
        The L of each array (L rows, L + 1 columns).
    log_conductance, log_conductance_err : ndarray
        Mean of ln G over the spanning samples of each size, and its
        standard error.
    n_spanning, n_samples : ndarray of int
        Spanning samples and samples drawn, per size.
    reference : tuple of float
        Grassberger's value and error, for comparison.

    See Also
    --------
    conductance_exponent : makes one.

    Examples
    --------
    >>> from condperc.circuit import conductance_exponent
    >>> r = conductance_exponent([4, 6], 8, rng=1)
    >>> r.sizes.tolist(), r.n_samples.tolist()
    ([4, 6], [8, 8])
    """

    t_over_nu: float
    t_over_nu_err: float
    sizes: np.ndarray
    log_conductance: np.ndarray
    log_conductance_err: np.ndarray
    n_spanning: np.ndarray
    n_samples: np.ndarray
    reference: tuple[float, float] = GRASSBERGER_T_OVER_NU

    def to_dict(self) -> dict:
        return dict(t_over_nu=self.t_over_nu, t_over_nu_err=self.t_over_nu_err,
                    sizes=self.sizes.tolist(), log_conductance=self.log_conductance.tolist(),
                    log_conductance_err=self.log_conductance_err.tolist(),
                    n_spanning=self.n_spanning.tolist(), n_samples=self.n_samples.tolist(),
                    reference=list(self.reference))


def conductance_exponent(sizes, samples: int, *, rng=None,
                         progress: bool = False) -> ConductanceExponent:
    """Estimate t/nu from the conductance of critical random resistor networks.

    Parameters
    ----------
    sizes : sequence of int
        Array sizes L (at least two distinct, each >= 2): L rows and L + 1
        columns, bus bars (zero electrode resistance) on the first and the
        last column, every bond of the lattice a 1 S resistor present with
        probability 1/2.
    samples : int
        Samples per size.
    rng : int or numpy.random.Generator, optional
        Seed; one generator drives all sizes in order.
    progress : bool
        Show a progress bar (tqdm).

    Returns
    -------
    ConductanceExponent

    Raises
    ------
    IllPosedFitError
        When fewer than two sizes have at least two spanning samples.

    Notes
    -----
    On ``L x (L+1)`` arrays the crossing probability at p = 1/2 is exactly
    1/2 for every L (self-duality), so about half the samples span.  The
    fit is of the *geometric* mean: ``ln G`` averaged over the spanning
    samples, against ``ln L``, weighted by the standard errors.  At p_c
    the distribution of ``G / G_typ`` tends to a size-independent limit,
    so the arithmetic and the geometric mean scale with the same exponent;
    but G is broadly distributed (a few samples with several parallel
    paths dominate the arithmetic mean), while ``ln G`` has a narrow,
    nearly Gaussian spread, so the geometric mean has the smaller
    statistical error for the same samples and a straightforward error
    bar.  Non-spanning samples (G = 0 exactly) have no logarithm and are
    left out; conditioning on spanning does not change the exponent.

    Complexity: ``samples`` Kirchhoff solves per size, each O(L^3) at
    worst (nested dissection) and much less after the reductions at p_c.

    See Also
    --------
    ConductanceExponent : the fit, with the reference value it is checked against.
    condperc.percolation.validate_bond_percolation : the same lattices' geometry.

    Examples
    --------
    >>> from condperc.circuit import conductance_exponent
    >>> r = conductance_exponent([4, 6], 8, rng=1)
    >>> bool(r.n_spanning.min() >= 2)  # about half of the samples span at p_c
    True
    """
    sizes = np.asarray(sizes)
    if sizes.dtype == object:
        raise CondpercError("sizes: need at least two integer sizes >= 2")
    if sizes.ndim != 1 or sizes.size < 2 or not np.issubdtype(sizes.dtype, np.integer) \
            or sizes.min() < 2:
        raise CondpercError("sizes: need at least two integer sizes >= 2")
    if np.unique(sizes).size < 2:
        raise CondpercError("sizes: need at least two distinct sizes")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 2:
        raise CondpercError(f"samples: must be an integer >= 2, got {samples!r}")
    gen = np.random.default_rng(rng)
    logs, errs, n_span = [], [], []
    total = int(sizes.size * samples)
    bar = None
    if progress:
        bar = tqdm(total=total, desc="conductance exponent")
    try:
        for size in sizes:
            size = int(size)
            params = preset("paper", rows=size, cols=size + 1, electrode_resistance=0.0,
                            contact_resistance=1.0)
            values = []
            for _ in range(samples):
                history = random_bond_history(size, size + 1, rng=gen)
                g = kirchhoff_solve(build_network(history, 0.5, params)).conductance
                if g > 0:
                    values.append(np.log(g))
                if bar is not None:
                    bar.update(1)
            values = np.asarray(values)
            n_span.append(values.size)
            logs.append(values.mean() if values.size else np.nan)
            errs.append(values.std(ddof=1) / np.sqrt(values.size) if values.size > 1
                        else np.nan)
    finally:
        if bar is not None:
            bar.close()
    logs, errs, n_span = np.array(logs), np.array(errs), np.array(n_span)
    ok = n_span >= 2
    if np.count_nonzero(ok) < 2:
        raise IllPosedFitError("conductance_exponent: fewer than two sizes with two or more "
                               "spanning samples; draw more samples")
    x = np.log(sizes[ok].astype(float))
    y = logs[ok]
    w = 1.0 / np.maximum(errs[ok], 1e-12)
    coef, cov = np.polyfit(x, y, 1, w=w, cov="unscaled") if ok.sum() > 2 else (
        np.polyfit(x, y, 1, w=w), None)
    if cov is None:
        # two points: propagate the two standard errors
        slope_err = float(np.hypot(errs[ok][0], errs[ok][1]) / abs(x[1] - x[0]))
    else:
        slope_err = float(np.sqrt(cov[0, 0]))
    return ConductanceExponent(-float(coef[0]), slope_err, sizes.astype(np.int64), logs, errs,
                               n_span, np.full(sizes.size, samples))
