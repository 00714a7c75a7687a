"""Critical exponents from P(p), S(p) and from the size dependence at p_c."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .._errors import CondpercError, IllPosedFitError
from ._onset import fit_onset
from ._validation import check_curve, check_sigma

__all__ = ["ExponentFit", "PowerLawFit", "fit_beta", "fit_gamma", "fit_power_law"]


@dataclass(frozen=True)
class ExponentFit:
    """Result of :func:`fit_beta` or :func:`fit_gamma`.

    Attributes
    ----------
    exponent, exponent_err : float
        The exponent (β or γ) and its standard error.
    p_c, p_c_err : float
        The critical point (fitted, or fixed with error 0).
    amplitude, amplitude_err : float
        Prefactor of the power law.
    n_points : int
        Points used.
    chi2 : float
        Sum of squared (weighted) residuals at the optimum.
    quantity : str
        ``"beta"`` or ``"gamma"``.

    See Also
    --------
    fit_beta, fit_gamma : Make one.
    scaling_relations : The other exponents from β and γ.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc.scaling import fit_beta
    >>> p = np.linspace(0.52, 0.8, 15)
    >>> f = fit_beta(p, 2 * (p - 0.5) ** 0.3, p_c=0.5)
    >>> f.quantity, round(f.exponent, 4), round(f.amplitude, 4)
    ('beta', 0.3, 2.0)
    """

    exponent: float
    exponent_err: float
    p_c: float
    p_c_err: float
    amplitude: float
    amplitude_err: float
    n_points: int
    chi2: float
    quantity: str

    def __repr__(self) -> str:
        """One line: the exponent with its error, p_c and the points."""
        return (f"ExponentFit({self.quantity} = {self.exponent:.4g} ± {self.exponent_err:.2g}, "
                f"p_c = {self.p_c:.4g}, {self.n_points} points)")


def fit_beta(
    p,
    P,
    *,
    p_c: float | None = None,
    sigma=None,
    absolute_sigma: bool = False,
    p_max: float | None = None,
    P_max: float | None = None,
) -> ExponentFit:
    """Fit ``P = a (p - p_c)^β`` above the threshold, as the paper did.

    Parameters
    ----------
    p : array_like of float
        Fraction of lattice bonds in contact (``ClusterStats.p_contact``).
    P : array_like of float
        The order parameter.  The exponent β belongs to the strength of the
        spanning cluster, P∞ (``ClusterStats.strength``).  The paper fitted
        its probability of a spanning cluster instead; that curve is a
        finite-size crossing function whose rise is not β, which is one
        reason its β = 2.1 is far from 2D percolation's 5/36.
    p_c : float, optional
        Fix the threshold (e.g. 1/2 for bond percolation).
    sigma, absolute_sigma, p_max, P_max
        As ``sigma``, ``absolute_sigma``, ``t_max`` and ``P_max`` of
        :func:`fit_onset`.

    Returns
    -------
    ExponentFit

    Raises
    ------
    CondpercError, IllPosedFitError
        As :func:`fit_onset`.

    Notes
    -----
    The same bounded least-squares fit as :func:`fit_onset` with p in
    place of t.

    See Also
    --------
    fit_gamma : The mean-size exponent.
    fit_onset : The same fit against etch time.
    scaling_relations : The other exponents from β and γ.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc.scaling import fit_beta
    >>> p = np.linspace(0.52, 0.8, 15)
    >>> f = fit_beta(p, 2 * (p - 0.5) ** 0.3, p_c=0.5)
    >>> f.quantity, round(f.exponent, 4), round(f.amplitude, 4)
    ('beta', 0.3, 2.0)
    """
    f = fit_onset(
        p,
        P,
        sigma=sigma,
        absolute_sigma=absolute_sigma,
        t_c=p_c,
        t_max=p_max,
        P_max=P_max,
        names=("p", "P"),
    )
    return ExponentFit(
        exponent=f.exponent,
        exponent_err=f.exponent_err,
        p_c=f.t_c,
        p_c_err=f.t_c_err,
        amplitude=f.amplitude,
        amplitude_err=f.amplitude_err,
        n_points=f.n_points,
        chi2=f.chi2,
        quantity="beta",
    )


def fit_gamma(
    p,
    S,
    *,
    p_c: float | None = None,
    side: str = "below",
    sigma=None,
    absolute_sigma: bool = False,
    window: float | None = None,
) -> ExponentFit:
    """Fit ``S = a |p - p_c|^(-γ)`` on one side of the peak of the mean size.

    Parameters
    ----------
    p : array_like of float
        Fraction of lattice bonds in contact.
    S : array_like of float
        Mean cluster size (``ClusterStats.mean_size``), positive on the
        points used.
    p_c : float, optional
        Fix the singular point.  Default: fitted, constrained to lie beyond
        the last point used (``side="below"``) or before the first
        (``side="above"``); the points used are those on that side of the
        maximum of ``S``.
    side : {"below", "above"}, optional
        Which side of the singularity to fit (the paper: below, p < p_c).
    sigma : array_like of float, optional
        Standard errors of ``S``.
    absolute_sigma : bool, optional
        As :func:`scipy.optimize.curve_fit`.
    window : float, optional
        Use only points with ``|p - p_ref| <= window``, ``p_ref`` being
        ``p_c`` if fixed, else the position of the maximum of ``S``.

    Returns
    -------
    ExponentFit

    Raises
    ------
    CondpercError
        If the input is malformed or ``S`` is not positive where fitted.
    IllPosedFitError
        If fewer than 3 points (4 with ``p_c`` free) are on the chosen
        side, or the covariance is undefined.

    Notes
    -----
    Least squares on ``log S = log a - γ log|p - p_c|`` (errors
    ``sigma / S``), so every decade of S weighs alike, with
    :func:`scipy.optimize.curve_fit`.

    See Also
    --------
    fit_beta : The strength exponent.
    scaling_relations : The other exponents from β and γ.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc.scaling import fit_gamma
    >>> p = np.linspace(0.2, 0.45, 12)
    >>> f = fit_gamma(p, 0.5 * (0.5 - p) ** -1.2, p_c=0.5)
    >>> f.quantity, round(f.exponent, 4)
    ('gamma', 1.2)
    """
    from scipy.optimize import OptimizeWarning, curve_fit  # slow to import: only when fitting

    if side not in ("below", "above"):
        raise CondpercError(f"side: must be 'below' or 'above', got {side!r}")
    p_raw = p
    p, S = check_curve(p, S, "p", "S")
    sigma = check_sigma(sigma, p, p_raw)
    sgn = -1.0 if side == "below" else 1.0  # sign of p - p_c on the fitted side
    if p_c is not None:
        p_ref = float(p_c)
        use = (p < p_ref) if side == "below" else (p > p_ref)
    else:
        k = int(np.argmax(S))
        p_ref = float(p[k])
        idx = np.arange(p.size)
        use = (idx < k) if side == "below" else (idx > k)
    if window is not None:
        use &= np.abs(p - p_ref) <= window
    p, S = p[use], S[use]
    sigma = None if sigma is None else sigma[use]
    need = 3 if p_c is not None else 4
    if p.size < need:
        raise IllPosedFitError(f"too few points {side} the peak of S: need {need}, got {p.size}")
    if np.any(S <= 0):
        raise CondpercError("S: must be positive where fitted")
    y = np.log(S)
    sig_y = None if sigma is None else sigma / S
    with warnings.catch_warnings():
        # A singular covariance is reported below as an ill-posed fit.
        warnings.simplefilter("ignore", OptimizeWarning)
        try:
            if p_c is not None:
                X = np.log(np.abs(p - p_ref))
                slope, icpt = np.polyfit(X, y, 1)
                fixed = p_ref

                def model(pp, g, loga):
                    return loga - g * np.log(np.abs(pp - fixed))

                popt, pcov = curve_fit(
                    model, p, y, p0=[-slope, icpt], sigma=sig_y, absolute_sigma=absolute_sigma
                )
                (g, loga), (g_err, loga_err) = popt, np.sqrt(np.diag(pcov))
                c, c_err = p_ref, 0.0
            else:
                edge = p.max() if side == "below" else p.min()
                span = p.max() - p.min()
                c0 = p_ref if p_ref != edge else edge - sgn * 0.05 * span
                X = np.log(np.abs(p - c0))
                slope, icpt = np.polyfit(X, y, 1)

                def model(pp, c, g, loga):
                    return loga - g * np.log(np.abs(pp - c))

                tiny = 1e-9 * max(span, 1e-300)
                lo_c, hi_c = (
                    (edge + tiny, edge + span)
                    if side == "below"
                    else (
                        edge - span,
                        edge - tiny,
                    )
                )
                c0 = min(max(c0, lo_c), hi_c)
                popt, pcov = curve_fit(
                    model,
                    p,
                    y,
                    p0=[c0, max(-slope, 1e-3), icpt],
                    sigma=sig_y,
                    absolute_sigma=absolute_sigma,
                    bounds=([lo_c, -50.0, -np.inf], [hi_c, 50.0, np.inf]),
                    method="trf",
                    max_nfev=10_000,
                )
                (c, g, loga), (c_err, g_err, loga_err) = popt, np.sqrt(np.diag(pcov))
        except (RuntimeError, ValueError) as exc:
            raise IllPosedFitError(f"gamma fit did not converge ({exc})") from None
    if not np.all(np.isfinite([c_err, g_err, loga_err])):
        raise IllPosedFitError("gamma fit: the covariance is undefined (degenerate data)")
    r = (y - model(p, *popt)) / (1.0 if sig_y is None else sig_y)
    a = float(np.exp(loga))
    return ExponentFit(
        exponent=float(g),
        exponent_err=float(g_err),
        p_c=float(c),
        p_c_err=float(c_err),
        amplitude=a,
        amplitude_err=a * float(loga_err),
        n_points=int(p.size),
        chi2=float(r @ r),
        quantity="gamma",
    )


@dataclass(frozen=True)
class PowerLawFit:
    """Result of :func:`fit_power_law`: ``y = a x**k (1 + b x**(-ω))``.

    Attributes
    ----------
    exponent, exponent_err : float
        k and its standard error.
    amplitude, amplitude_err : float
        a and its standard error.
    correction_exponent : float or None
        ω, when a correction to scaling was included (fixed, not fitted).
    correction_amplitude, correction_amplitude_err : float
        b and its standard error (0 without a correction).
    n_points : int
    chi2 : float
        Weighted sum of squared residuals of log y.
    dof : int
        Degrees of freedom, ``n_points`` minus the number of parameters.

    See Also
    --------
    fit_power_law : Makes one.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc.scaling import fit_power_law
    >>> L = np.array([8.0, 16.0, 32.0, 64.0])
    >>> f = fit_power_law(L, 3 * L ** -0.75)
    >>> round(f.exponent, 6), round(f.amplitude, 6)
    (-0.75, 3.0)
    """

    exponent: float
    exponent_err: float
    amplitude: float
    amplitude_err: float
    n_points: int
    chi2: float
    dof: int
    correction_exponent: float | None = None
    correction_amplitude: float = 0.0
    correction_amplitude_err: float = 0.0

    def __repr__(self) -> str:
        """One line: the exponent with its error, the amplitude and the points."""
        corr = ("" if self.correction_exponent is None
                else f", correction x^-{self.correction_exponent:g}")
        return (f"PowerLawFit(exponent = {self.exponent:.4g} ± {self.exponent_err:.2g}, "
                f"a = {self.amplitude:.4g}{corr}, {self.n_points} points)")


def fit_power_law(x, y, *, sigma=None, correction: float | None = None) -> PowerLawFit:
    """Weighted least-squares fit of ``y = a x^k``, optionally ``a x^k (1 + b x^(-ω))``.

    Parameters
    ----------
    x, y : array_like of float
        Positive data (e.g. array sizes L and a statistic at p_c).
    sigma : array_like of float, optional
        Standard errors of ``y``, taken as absolute (errors of log y are
        ``sigma / y``).  Without them the errors are scaled by the
        residuals, which needs one point more than there are parameters.
    correction : float, optional
        The exponent ω > 0 of a leading correction to scaling, held fixed
        (e.g. 1 for the analytic and free-boundary corrections of finite
        arrays); its amplitude b is fitted.

    Returns
    -------
    PowerLawFit

    Raises
    ------
    CondpercError
        If the data are malformed or not positive, or ``correction`` is not
        a positive number.
    IllPosedFitError
        If there are too few distinct x for the parameters (2, or 3 with a
        correction; one more without ``sigma``).

    Notes
    -----
    Without a correction, linear least squares on ``log y = log a + k log
    x``; with one, :func:`scipy.optimize.curve_fit` on ``log y = log a +
    k log x + log(1 + b x^(-ω))`` started from the linear fit.

    See Also
    --------
    fit_collapse : p_c and ν from the crossing probabilities.
    condperc.percolation.validate_bond_percolation : Fits β/ν and γ/ν with it.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc.scaling import fit_power_law
    >>> L = np.array([8.0, 16.0, 32.0, 64.0])
    >>> f = fit_power_law(L, 3 * L ** -0.75)
    >>> round(f.exponent, 6), round(f.amplitude, 6)
    (-0.75, 3.0)
    """
    x_raw = x
    x, y = check_curve(x, y, "x", "y")
    sigma = check_sigma(sigma, x, x_raw)
    if np.any(x <= 0) or np.any(y <= 0):
        raise CondpercError("x, y: must be positive for a power-law fit")
    if correction is not None and not (np.isfinite(correction) and correction > 0):
        raise CondpercError(f"correction: must be a positive exponent, got {correction!r}")
    n_par = 2 if correction is None else 3
    need = n_par if sigma is not None else n_par + 1
    if x.size < need or np.unique(x).size < n_par:
        raise IllPosedFitError(
            f"too few points for a power law with {n_par} parameters: need {need}, got {x.size}"
        )
    X = np.column_stack((np.ones(x.size), np.log(x)))
    Y = np.log(y)
    w = np.ones(x.size) if sigma is None else y / sigma  # 1 / sigma of log y
    coef, *_ = np.linalg.lstsq(X * w[:, None], Y * w, rcond=None)
    dof = x.size - n_par
    b = b_err = 0.0
    if correction is None:
        r = (Y - X @ coef) * w
        chi2 = float(r @ r)
        cov = np.linalg.inv((X * w[:, None]).T @ (X * w[:, None]))
        if sigma is None:
            cov = cov * chi2 / dof
        loga, k = coef
        loga_err, k_err = np.sqrt(np.diag(cov))
    else:
        from scipy.optimize import OptimizeWarning, curve_fit  # slow to import: only when fitting

        omega = float(correction)

        def model(xx, la, kk, bb):
            return la + kk * np.log(xx) + np.log(np.maximum(1.0 + bb * xx**-omega, 1e-300))

        with warnings.catch_warnings():
            # A singular covariance is reported below as an ill-posed fit.
            warnings.simplefilter("ignore", OptimizeWarning)
            try:
                popt, pcov = curve_fit(
                    model,
                    x,
                    Y,
                    p0=[coef[0], coef[1], 0.0],
                    sigma=1.0 / w,
                    absolute_sigma=sigma is not None,
                    maxfev=20_000,
                )
            except (RuntimeError, ValueError) as exc:
                raise IllPosedFitError(f"power-law fit did not converge ({exc})") from None
        r = (Y - model(x, *popt)) * w
        chi2 = float(r @ r)
        (loga, k, b), (loga_err, k_err, b_err) = popt, np.sqrt(np.diag(pcov))
        if not np.all(np.isfinite([loga_err, k_err, b_err])):
            raise IllPosedFitError("power-law fit: the covariance is undefined")
    a = float(np.exp(loga))
    return PowerLawFit(
        exponent=float(k),
        exponent_err=float(k_err),
        amplitude=a,
        amplitude_err=a * float(loga_err),
        n_points=int(x.size),
        chi2=chi2,
        dof=int(dof),
        correction_exponent=None if correction is None else float(correction),
        correction_amplitude=float(b),
        correction_amplitude_err=float(b_err),
    )
