"""Finite-size scaling of crossing probabilities by data collapse."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._errors import CondpercError, IllPosedFitError

__all__ = ["CollapseFit", "fit_collapse"]


@dataclass(frozen=True)
class CollapseFit:
    """Result of :func:`fit_collapse`.

    The crossing probabilities of all sizes fall on one curve
    ``R = f((p - p_c) L^(1/ν))``.

    Attributes
    ----------
    p_c, p_c_err : float
        Threshold (or critical etch time) and its bootstrap standard error.
    nu, nu_err : float
        Correlation-length exponent and its bootstrap standard error.
    chi2_per_dof : float
        Quality of the collapse at the optimum: weighted squared
        deviations from the master polynomial per degree of freedom
        (binomial errors, ignoring the correlations between the points of
        one sample; of order 1 for a good collapse).
    n_points : int
        Points inside the window, over all sizes.
    n_bootstrap : int
        Bootstrap resamples behind the errors.
    sizes : tuple of int
        The linear sizes L.
    order : int
        Degree of the master polynomial.

    See Also
    --------
    fit_collapse : Makes one.
    condperc.plotting.plot_fss : Draws the collapse.

    Examples
    --------
    Crossing probabilities drawn from a scaling form with p_c = 1/2:

    >>> import numpy as np
    >>> from scipy.special import ndtr
    >>> from condperc.scaling import fit_collapse
    >>> rng = np.random.default_rng(0)
    >>> sizes, p = [8, 16, 32], np.linspace(0.4, 0.6, 11)
    >>> crossings = [rng.random((400, p.size)) < ndtr(4 * (p - 0.5) * L ** 0.75) for L in sizes]
    >>> f = fit_collapse(sizes, p, crossings, rng=1, n_bootstrap=20)
    >>> round(f.p_c, 2)
    0.5
    """

    p_c: float
    p_c_err: float
    nu: float
    nu_err: float
    chi2_per_dof: float
    n_points: int
    n_bootstrap: int
    sizes: tuple
    order: int

    def __repr__(self) -> str:
        """One line: p_c and ν with their errors and the sizes."""
        return (f"CollapseFit(p_c = {self.p_c:.4g} ± {self.p_c_err:.2g}, nu = {self.nu:.4g} ± "
                f"{self.nu_err:.2g}, L = {', '.join(f'{s:g}' for s in self.sizes)})")

    def scaled(self, p, L) -> np.ndarray:
        """The scaling variable ``(p - p_c) L^(1/ν)``."""
        return (np.asarray(p, dtype=np.float64) - self.p_c) * float(L) ** (1.0 / self.nu)


def _check(sizes, p, crossings):
    try:
        L = np.asarray(sizes, dtype=np.float64).ravel()
    except (TypeError, ValueError) as exc:
        raise CondpercError(f"sizes: not an array of numbers ({exc})") from None
    if L.size < 2:
        raise IllPosedFitError(f"sizes: a collapse needs at least 2 sizes, got {L.size}")
    if not np.all(np.isfinite(L)) or np.any(L <= 0):
        raise CondpercError("sizes: must be positive and finite")
    if len(crossings) != L.size:
        raise CondpercError(
            f"crossings: need one (samples, points) array per size ({L.size}), got {len(crossings)}"
        )
    ps = [p] * L.size if np.ndim(p[0]) == 0 else list(p)
    if len(ps) != L.size:
        raise CondpercError(f"p: need one array per size ({L.size}) or one shared, got {len(ps)}")
    out_p, out_c = [], []
    for k, (pk, ck) in enumerate(zip(ps, crossings, strict=True)):
        pk = np.asarray(pk, dtype=np.float64)
        ck = np.asarray(ck, dtype=np.float64)
        if pk.ndim != 1 or not np.all(np.isfinite(pk)):
            raise CondpercError(f"p: entry {k} must be a 1-D array of finite numbers")
        if ck.ndim != 2 or ck.shape[1] != pk.size or ck.shape[0] < 2:
            raise CondpercError(
                f"crossings: entry {k} must have shape (samples >= 2, {pk.size}), got {ck.shape}"
            )
        if not np.all((ck == 0) | (ck == 1)):
            raise CondpercError(f"crossings: entry {k} must hold 0/1 (or bool) per sample")
        out_p.append(pk)
        out_c.append(ck)
    return L, out_p, out_c


def _means(crossings):
    R = [c.mean(axis=0) for c in crossings]
    sig = []
    for c, r in zip(crossings, R, strict=True):
        n = c.shape[0]
        rc = np.clip(r, 0.5 / n, 1 - 0.5 / n)  # no zero error bars at 0 or 1
        sig.append(np.sqrt(rc * (1 - rc) / n))
    return R, sig


def _chi2(params, P, w, logL, p, order):
    p_c, theta = params
    # theta = 1/nu; outside (0, 10) the scaled variable over- or underflows (a failed
    # collapse lets Nelder-Mead wander there), and no percolation-like nu lives there
    if not 0.0 < theta < 10.0:
        return np.inf
    x = (p - p_c) * np.exp(theta * logL)
    sd = x.std()
    if not np.isfinite(sd) or sd == 0:
        return np.inf
    x = (x - x.mean()) / sd
    A = np.vander(x, order + 1) * w[:, None]
    b = P * w
    coef, *_ = np.linalg.lstsq(A, b, rcond=None)
    r = A @ coef - b
    return float(r @ r)


def _best(P, w, logL, p, order, start):
    from scipy.optimize import minimize  # slow to import: only when fitting

    p_c0, th0 = start
    if th0 is None:
        grid = np.linspace(0.2, 2.5, 47)
        th0 = grid[int(np.argmin([_chi2((p_c0, th), P, w, logL, p, order) for th in grid]))]
    step = max(np.ptp(p) / 20, 1e-6)
    res = minimize(
        _chi2,
        x0=[p_c0, th0],
        args=(P, w, logL, p, order),
        method="Nelder-Mead",
        options={
            "initial_simplex": [[p_c0, th0], [p_c0 + step, th0], [p_c0, th0 + 0.1]],
            "xatol": 1e-7,
            "fatol": 1e-9,
            "maxiter": 4000,
        },
    )
    return res.x, float(res.fun)


def fit_collapse(
    sizes,
    p,
    crossings,
    *,
    window: tuple[float, float] = (0.1, 0.9),
    order: int = 3,
    n_bootstrap: int = 200,
    rng=None,
) -> CollapseFit:
    """Threshold and ν from the collapse of crossing-probability curves.

    Parameters
    ----------
    sizes : array_like of float, shape (K,)
        Linear sizes L of the arrays (K >= 2).
    p : sequence of K 1-D arrays, or one 1-D array shared by all sizes
        Control parameter (bond fraction p, or etch time t) of each point.
    crossings : sequence of K arrays, shape (n_samples_k, len(p_k))
        Whether each sample crossed at each point (0/1 or bool).  Keeping
        the samples, rather than their means, lets the bootstrap resample
        whole runs, so the correlation between the points of one run is
        accounted for in the errors.
    window : (float, float), optional
        Use the points whose crossing probability lies in this range, where
        the master curve is smooth and the binomial errors are not tiny.
    order : int, optional
        Degree of the master polynomial f.
    n_bootstrap : int, optional
        Number of bootstrap resamples for the errors (0: errors are NaN).
    rng : seed or numpy.random.Generator, optional
        Randomness of the bootstrap (keyword only).

    Returns
    -------
    CollapseFit

    Raises
    ------
    CondpercError
        If the inputs are malformed.
    IllPosedFitError
        If there are fewer than 2 sizes, or too few points in the window
        (fewer than ``order + 4``, or fewer than 2 sizes with points there).

    Notes
    -----
    For trial ``(p_c, 1/ν)`` all points in the window are mapped to
    ``x = (p - p_c) L^(1/ν)`` and one polynomial of degree ``order`` in x
    is fitted to them by weighted least squares (binomial errors); the
    collapse minimises that fit's chi-squared over ``(p_c, 1/ν)`` (a grid
    in 1/ν, then Nelder-Mead).  The errors are the standard deviations of
    the estimates over bootstrap resamples of the samples of each size,
    with the window's points held fixed.  Cost O(B · I · n · order²) for B
    resamples, I iterations and n points.

    See Also
    --------
    fit_power_law : The size dependence of a statistic at p_c.
    condperc.percolation.validate_bond_percolation : Runs it on bond percolation.

    Examples
    --------
    Crossing probabilities drawn from a scaling form with p_c = 1/2:

    >>> import numpy as np
    >>> from scipy.special import ndtr
    >>> from condperc.scaling import fit_collapse
    >>> rng = np.random.default_rng(0)
    >>> sizes, p = [8, 16, 32], np.linspace(0.4, 0.6, 11)
    >>> crossings = [rng.random((400, p.size)) < ndtr(4 * (p - 0.5) * L ** 0.75) for L in sizes]
    >>> f = fit_collapse(sizes, p, crossings, rng=1, n_bootstrap=20)
    >>> round(f.p_c, 2)
    0.5
    """
    L, ps, cs = _check(sizes, p, crossings)
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 1:
        raise CondpercError(f"order: must be a positive integer, got {order!r}")
    lo, hi = window
    if not 0 <= lo < hi <= 1:
        raise CondpercError(f"window: must satisfy 0 <= lo < hi <= 1, got {window!r}")
    rng = np.random.default_rng(rng)
    R, sig = _means(cs)
    sel = [(r >= lo) & (r <= hi) for r in R]
    n_pts = int(sum(s.sum() for s in sel))
    if n_pts < order + 4 or sum(bool(s.any()) for s in sel) < 2:
        raise IllPosedFitError(
            f"too few points with crossing probability in {window}: {n_pts} "
            f"(need {order + 4} from at least 2 sizes)"
        )
    logL = np.concatenate([np.full(s.sum(), np.log(Lk)) for s, Lk in zip(sel, L, strict=True)])
    pp = np.concatenate([pk[s] for pk, s in zip(ps, sel, strict=True)])

    def stack(R, sig):
        P = np.concatenate([r[s] for r, s in zip(R, sel, strict=True)])
        w = 1.0 / np.concatenate([g[s] for g, s in zip(sig, sel, strict=True)])
        return P, w

    P, w = stack(R, sig)
    # Start: where the largest size crosses 1/2.
    kmax = int(np.argmax(L))
    rk, pk = R[kmax], ps[kmax]
    up = np.flatnonzero((rk[:-1] < 0.5) & (rk[1:] >= 0.5))
    if up.size:
        a = up[0]
        p_c0 = pk[a] + (0.5 - rk[a]) * (pk[a + 1] - pk[a]) / (rk[a + 1] - rk[a])
    else:
        p_c0 = float(np.median(pp))
    (p_c, theta), chi2 = _best(P, w, logL, pp, order, (p_c0, None))
    dof = n_pts - (order + 1) - 2
    boot = []
    for _ in range(n_bootstrap):
        resampled = [c[rng.integers(c.shape[0], size=c.shape[0])] for c in cs]
        Pb, wb = stack(*_means(resampled))
        boot.append(_best(Pb, wb, logL, pp, order, (p_c, theta))[0])
    if boot:
        b = np.array(boot)
        p_c_err = float(b[:, 0].std(ddof=1)) if len(b) > 1 else np.nan
        nu_err = float((1.0 / b[:, 1]).std(ddof=1)) if len(b) > 1 else np.nan
    else:
        p_c_err = nu_err = np.nan
    return CollapseFit(
        p_c=float(p_c),
        p_c_err=p_c_err,
        nu=float(1.0 / theta),
        nu_err=nu_err,
        chi2_per_dof=chi2 / dof if dof > 0 else np.nan,
        n_points=n_pts,
        n_bootstrap=int(n_bootstrap),
        sizes=tuple(int(x) if float(x).is_integer() else float(x) for x in L),
        order=int(order),
    )
