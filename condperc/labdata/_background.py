"""Fitting a lab curve whose current has a leakage baseline.

Before any cluster spans, a lab's current is not zero: the etchant and the
template conduct in parallel with the array.  :func:`fit_background` fits

    I_lab(τ_lab) ≈ a · Ī((τ_lab − t0) / τ) + I_bg

with the background current I_bg as a fourth parameter beside τ, t0 and a.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .._errors import IllPosedFitError
from ._curve import LabCurve
from ._fit import _NAMES, LabFit, PoorFitError, _assess, _covariance, _failure, _unresolved, fit
from ._model import ScaledModel, as_model
from ._onset import estimate_noise, lab_onset

__all__ = ["BackgroundFit", "fit_background"]


@dataclass(frozen=True, eq=False)
class BackgroundFit:
    """A lab fit with a background current.

    Attributes
    ----------
    fit : LabFit
        τ, t0 and a fitted jointly with the background: the scales, the
        errors and covariance of the joint fit (its (τ, t0, a) block), R²,
        band and residuals of the lab curve minus the background (its
        ``curve``).
    background_A, background_A_err : float
        The background current I_bg (A) and its standard error.
    background_S : float or None
        I_bg / V: the leakage conductance, with the lab's bias (or, for a
        conductance fit, the model's bias the curve is expressed at);
        None when the bias is unknown.
    background_S_err : float or None

    See Also
    --------
    fit_background : Makes one.
    LabFit : The fit without a background.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc import labdata
    >>> model = labdata.demo_model()
    >>> curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
    ...                                 noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    >>> b = labdata.fit_background(curve, model)
    >>> abs(b.fit.time_scale_s - 120) < 3 * b.fit.time_scale_s_err
    True
    """

    fit: LabFit
    background_A: float
    background_A_err: float
    background_S: float | None
    background_S_err: float | None

    def __repr__(self) -> str:
        """One line: the background current and the fit's scales."""
        return (f"BackgroundFit(I_bg = {self.background_A:.3g} ± {self.background_A_err:.2g} A, "
                f"{self.fit!r})")

    @property
    def ok(self) -> bool:
        return self.fit.ok

    def to_dict(self) -> dict:
        """The fit's JSON summary with the background entries added."""
        def num(x):
            return None if x is None or not math.isfinite(x) else float(x)

        return {**self.fit.to_dict(), "background_A": num(self.background_A),
                "background_A_err": num(self.background_A_err),
                "background_S": num(self.background_S),
                "background_S_err": num(self.background_S_err)}


def _baseline(curve: LabCurve, noise: float) -> float:
    """Median current before the lab onset (the first tenth of the points without one)."""
    try:
        onset = lab_onset(curve, noise_A=noise)
    except IllPosedFitError:
        onset = -math.inf
    before = curve.current_A[curve.time_s < onset]
    if before.size < 3:
        before = curve.current_A[: max(3, curve.n_points // 10)]
    return float(np.median(before))


def fit_background(curve: LabCurve, model, *, check: bool = True, **options) -> BackgroundFit:
    """Fit τ, t0, a and a background current I_bg to a lab curve.

    Parameters
    ----------
    curve : LabCurve
    model : ModelCurve, ExperimentResult, path or table
        As for :func:`~condperc.labdata.fit`.
    check : bool
        Raise :class:`~condperc.labdata.PoorFitError` for a fit that fails
        the quality checks (default); ``.result`` is then the
        :class:`BackgroundFit`.
    **options
        The options of :func:`~condperc.labdata.fit` (loss, band, quantity,
        bias_voltage, etch_rate, time_scale_s, time_offset_s, ...).

    Returns
    -------
    BackgroundFit

    Notes
    -----
    The start: I_bg from the median lab current before the lab onset, and
    τ, t0, a from :func:`~condperc.labdata.fit` of the curve minus it.  The
    four (or fewer, with fixed scales) parameters are then fitted together
    by robust least squares with the same loss and soft margin; the errors
    come from the joint covariance (Huber's correction, as in ``fit``), so
    the uncertainty of the background is in the errors of τ, t0 and a.
    The background is constant: a drifting baseline is not modelled.

    Raises
    ------
    PoorFitError
        With ``check``, when the fit fails the quality checks.
    IllPosedFitError
        If the curve cannot determine the scales.

    See Also
    --------
    fit : The same without a background.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc import labdata
    >>> model = labdata.demo_model()
    >>> curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
    ...                                 noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    >>> b = labdata.fit_background(curve, model)
    >>> type(b).__name__
    'BackgroundFit'
    """
    from scipy.optimize import least_squares  # lazy: keeps `import condperc` fast

    model = as_model(model, band=options.get("band", "auto"),
                     band_k=options.get("band_k", 1.0))
    noise = estimate_noise(curve.current_A) if isinstance(curve, LabCurve) else 0.0
    b0 = _baseline(curve, noise) if isinstance(curve, LabCurve) else 0.0
    shifted = dataclasses.replace(curve, current_A=curve.current_A - b0)
    start = fit(shifted, model, check=False, **options)
    # the curve as fitted (a conductance fit works on I V_model / V_lab)
    lab = dataclasses.replace(start.curve, current_A=start.curve.current_A + b0)
    t, i = lab.time_s, lab.current_A
    scale = float(np.max(np.abs(i))) or 1.0
    f_scale = start.f_scale_A
    free = np.array([name not in start.fixed for name in _NAMES] + [True])
    full = np.array([start.time_scale_s, start.time_offset_s, start.current_scale, b0])

    def expand(xf):
        x = full.copy()
        x[free] = xf
        return x

    def resid(xf):
        tau, t0, a, b = expand(xf)
        return (a * model.mean((t - t0) / tau) + b - i) / scale

    def jac(xf):
        tau, t0, a, _ = expand(xf)
        u = (t - t0) / tau
        d = model.mean_derivative(u)
        jm = np.column_stack((-a * d * u / tau, -a * d / tau, model.mean(u),
                              np.ones_like(u))) / scale
        return jm[:, free]

    lower = np.array([full[0] * 1e-6, -np.inf, -np.inf, -np.inf])[free]
    res = least_squares(resid, full[free], jac=jac, bounds=(lower, np.inf), loss=start.loss,
                        f_scale=f_scale / scale, x_scale="jac", method="trf")
    x = expand(res.x)
    jm = jac(res.x)
    sv = np.linalg.svd(jm, compute_uv=False)
    if sv[-1] <= 1e-10 * sv[0] or not np.all(np.isfinite(sv)):
        raise IllPosedFitError(f"{curve._name}: the lab curve does not determine the "
                               "background beside the scales (no baseline before the onset?)")
    cov4 = np.full((4, 4), np.nan)
    cov4[np.ix_(free, free)] = _covariance(jm, resid(res.x), start.loss, f_scale / scale)
    err = np.sqrt(np.diag(cov4))
    cov = cov4[:3, :3].copy()
    cov.flags.writeable = False
    subtracted = dataclasses.replace(
        lab, current_A=lab.current_A - x[3],
        notes=(*lab.notes, f"background {x[3]:.6g} A subtracted (fitted)"))
    scaled = ScaledModel(model, x[0], x[1], x[2])
    residuals, r2, outside, beyond = _assess(subtracted, scaled, noise, start.noise_k,
                                             options.get("min_run", 2))
    result = dataclasses.replace(
        start, time_scale_s=float(x[0]), time_scale_s_err=float(err[0]),
        time_offset_s=float(x[1]), time_offset_s_err=float(err[1]),
        current_scale=float(x[2]), current_scale_err=float(err[2]), covariance=cov,
        r_squared=r2, outside_band=outside, n_beyond_model=beyond, residuals_A=residuals,
        curve=subtracted, nfev=start.nfev + int(res.nfev),
        failure=_failure(r2, x[:3], err[:3], free[:3], _unresolved(subtracted, model, x)))
    volts = model.bias_voltage if result.quantity == "conductance" else result.lab_bias_V
    g = g_err = None
    if volts:
        g, g_err = float(x[3] / volts), float(err[3] / abs(volts))
    out = BackgroundFit(result, float(x[3]), float(err[3]), g, g_err)
    if check and result.failure is not None:
        raise PoorFitError(f"{curve._name}: the fit failed: {result.failure}", out)
    return out
