"""Onset fits: y = a (x - x_c)^k above a threshold x_c, zero below.

This is the paper's fit of the percolation probability versus etch time,
P = a (t - t_c)^x, and (with p in place of t) its fit of β from P(p).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .._errors import CondpercError, IllPosedFitError
from ._validation import check_curve, check_sigma

__all__ = ["OnsetFit", "fit_onset"]


@dataclass(frozen=True)
class OnsetFit:
    """Result of :func:`fit_onset`: ``P = amplitude * (t - t_c)**exponent`` for t > t_c.

    Attributes
    ----------
    t_c, exponent, amplitude : float
        Best-fit onset, exponent x and amplitude a.
    t_c_err, exponent_err, amplitude_err : float
        Their standard errors from the fit's covariance (scaled by the
        residuals unless ``sigma`` was given with ``absolute_sigma=True``).
        ``t_c_err`` is 0 when ``t_c`` was fixed.
    n_points : int
        Number of points the fit used (the zero just below the onset and
        every point above it, within the window).
    chi2 : float
        Sum of squared (weighted) residuals at the optimum.

    See Also
    --------
    fit_onset : Makes one.
    condperc.plotting.plot_spanning : Draws it over P_span(t).

    Examples
    --------
    >>> import numpy as np
    >>> from condperc.scaling import fit_onset
    >>> t = np.arange(1.0, 14.0)
    >>> P = 0.01 * np.clip(t - 4, 0, None) ** 2.8       # the paper's t_c = 4, x = 2.8
    >>> f = fit_onset(t, P)
    >>> round(f.t_c, 3), round(f.exponent, 3)
    (4.0, 2.8)
    """

    t_c: float
    t_c_err: float
    exponent: float
    exponent_err: float
    amplitude: float
    amplitude_err: float
    n_points: int
    chi2: float

    def __repr__(self) -> str:
        """One line: t_c and x with their errors, the amplitude and the points."""
        return (f"OnsetFit(t_c = {self.t_c:.4g} ± {self.t_c_err:.2g}, x = {self.exponent:.4g} ± "
                f"{self.exponent_err:.2g}, a = {self.amplitude:.4g}, {self.n_points} points)")

    def __call__(self, t) -> np.ndarray:
        """The fitted curve at ``t`` (zero at and below ``t_c``)."""
        return _model(np.asarray(t, dtype=np.float64), self.t_c, self.exponent, self.amplitude)


def _model(t, t_c, exponent, amplitude):
    # zero at and below t_c; evaluating 0**x there would divide by zero for x <= 0
    d = np.asarray(t - t_c, dtype=np.float64)
    out = np.zeros(d.shape)
    above = d > 0
    out[above] = amplitude * d[above] ** exponent
    return out


def fit_onset(
    t,
    P,
    *,
    sigma=None,
    absolute_sigma: bool = False,
    t_c: float | None = None,
    t_max: float | None = None,
    P_max: float | None = None,
    names: tuple[str, str] = ("t", "P"),
) -> OnsetFit:
    """Fit ``P = a (t - t_c)^x`` to a curve that is zero up to an onset ``t_c``.

    This is the paper's fit of the probability of a spanning cluster
    against etch time (its result: t_c = 4, x = 2.8).

    Parameters
    ----------
    t, P : array_like of float, shape (n,)
        The curve, in any order.
    sigma : array_like of float, optional
        Standard errors of ``P`` (for an ensemble of ``n`` runs the
        binomial ``sqrt(P (1 - P) / n)``, floored away from 0).  Default:
        unweighted.
    absolute_sigma : bool, optional
        Take ``sigma`` as absolute errors instead of relative weights
        (as :func:`scipy.optimize.curve_fit`).
    t_c : float, optional
        Fix the onset instead of fitting it.
    t_max, P_max : float, optional
        Use only points with ``t <= t_max`` and, from the first point with
        ``P > P_max`` on, none (the power law describes the onset, not the
        saturation at P = 1).
    names : (str, str), optional
        Names of ``t`` and ``P`` in error messages.

    Returns
    -------
    OnsetFit

    Raises
    ------
    CondpercError
        If the input is malformed (lengths, NaN, bad sigma).
    IllPosedFitError
        If there is no onset within the data (``P`` is zero everywhere, or
        already positive at the first point, when ``t_c`` is not fixed), if
        fewer than 3 points lie above the onset (2 with ``t_c`` fixed), or
        if the fit's covariance is undefined.

    Notes
    -----
    Bounded non-linear least squares (:func:`scipy.optimize.curve_fit`,
    trust-region reflective) on the points from the last zero before the
    onset on.  ``t_c`` is bounded to lie between one step below that zero
    and the first positive point; the start is the best of a grid of
    ``t_c`` values, each with a log-log linear fit of ``a`` and ``x``.
    Cost O(n) per iteration.

    See Also
    --------
    fit_beta : The same fit against the contact fraction p.
    condperc.plotting.onset_fit_problem : Why a fit would be ill-posed.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc.scaling import fit_onset
    >>> t = np.arange(1.0, 14.0)
    >>> P = 0.01 * np.clip(t - 4, 0, None) ** 2.8       # the paper's t_c = 4, x = 2.8
    >>> f = fit_onset(t, P)
    >>> round(f.t_c, 3), round(f.exponent, 3)
    (4.0, 2.8)
    """
    from scipy.optimize import OptimizeWarning, curve_fit  # slow to import: only when fitting

    tn, Pn = names
    t_raw = t
    t, P = check_curve(t, P, tn, Pn)
    sigma = check_sigma(sigma, t, t_raw)
    keep = np.ones(t.size, bool)
    if t_max is not None:
        keep &= t <= t_max
    if P_max is not None:
        over = np.flatnonzero(P > P_max)
        if over.size:
            keep[over[0] :] = False
    t, P = t[keep], P[keep]
    sigma = None if sigma is None else sigma[keep]
    if np.any(P < 0):
        raise CondpercError(f"{Pn}: must be non-negative for an onset fit")
    pos = np.flatnonzero(P > 0)
    if pos.size == 0:
        raise IllPosedFitError(f"no onset in range: {Pn} is 0 at every {tn} used")
    if t_c is None:
        if pos[0] == 0:
            raise IllPosedFitError(
                f"no onset in range: {Pn} > 0 already at the first {tn} ({t[0]:g}); "
                f"give points below the onset or fix t_c"
            )
        use = np.arange(t.size) >= pos[0] - 1  # the last zero below the onset on
        need = 3
    else:
        t_c = float(t_c)
        use = t > t_c
        need = 2
    t, P = t[use], P[use]
    sigma = None if sigma is None else sigma[use]
    above = int(np.count_nonzero(P > 0))
    if above < need:
        raise IllPosedFitError(
            f"too few points above the onset: need {need} with {Pn} > 0, got {above}"
        )

    if t_c is None:
        step = t[1] - t[0]
        lo, hi = t[0] - step, t[1]
        grid = lo + (hi - lo) * np.linspace(0.0, 1.0, 41)[:-1]
        best = min(((*_loglinear_start(t, P, sigma, c), c) for c in grid), key=lambda r: r[0])
        _, x0, a0, c0 = best

        def model(tt, c, x, a):
            return _model(tt, c, x, a)

        p0 = [c0, x0, a0]
        bounds = ([lo, 1e-6, 0.0], [hi - 1e-9 * max(abs(hi), 1.0), 100.0, np.inf])
    else:
        _, x0, a0 = _loglinear_start(t, P, sigma, t_c)
        fixed = t_c

        def model(tt, x, a):
            return _model(tt, fixed, x, a)

        p0 = [x0, a0]
        bounds = ([1e-6, 0.0], [100.0, np.inf])
    p0 = [min(max(v, b0), b1) for v, b0, b1 in zip(p0, bounds[0], bounds[1], strict=True)]
    try:
        with warnings.catch_warnings():
            # A singular covariance is reported below as an ill-posed fit.
            warnings.simplefilter("ignore", OptimizeWarning)
            popt, pcov = curve_fit(
                model,
                t,
                P,
                p0=p0,
                sigma=sigma,
                absolute_sigma=absolute_sigma,
                bounds=bounds,
                method="trf",
                max_nfev=10_000,
            )
    except (RuntimeError, ValueError) as exc:
        raise IllPosedFitError(f"onset fit did not converge ({exc})") from None
    resid = (P - model(t, *popt)) / (1.0 if sigma is None else sigma)
    err = np.sqrt(np.diag(pcov))
    if not np.all(np.isfinite(err)):
        raise IllPosedFitError("onset fit: the covariance is undefined (degenerate data)")
    if t_c is None:
        (c, x, a), (c_err, x_err, a_err) = popt, err
    else:
        (x, a), (x_err, a_err) = popt, err
        c, c_err = t_c, 0.0
    return OnsetFit(
        t_c=float(c),
        t_c_err=float(c_err),
        exponent=float(x),
        exponent_err=float(x_err),
        amplitude=float(a),
        amplitude_err=float(a_err),
        n_points=int(t.size),
        chi2=float(resid @ resid),
    )


def _loglinear_start(t, P, sigma, c):
    """(sse, x, a) of log P = log a + x log(t - c) on the positive points."""
    m = (P > 0) & (t > c)
    if np.count_nonzero(m) < 2:
        return (np.inf, 1.0, float(P.max()))
    X = np.log(t[m] - c)
    Y = np.log(P[m])
    x, loga = np.polyfit(X, Y, 1)
    a = float(np.exp(loga))
    w = 1.0 if sigma is None else 1.0 / sigma
    r = (P - _model(t, c, x, a)) * w
    return (float(np.sum(r * r)), float(x), a)
