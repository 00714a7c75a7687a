"""Fitting the model's current curve to a lab curve, and predicting it from an etch rate.

The model gives the mean current Ī(t) against the dimensionless etch time
t.  A lab records I against real time τ_lab.  :func:`fit` finds the time
scale τ (lab seconds per etch-time unit), the offset t0 (s) and the current
scale a of

    I_lab(τ_lab) ≈ a · Ī((τ_lab − t0) / τ)

by robust least squares.  :func:`predict` goes the other way: a known etch
rate fixes τ = v0 / etch_rate, and the model's curve is placed on the lab's
time axis without fitting; :func:`compare` scores such a fixed prediction
against a lab curve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._errors import IllPosedFitError, ParameterError
from ._model import ModelCurve, ScaledModel, as_model
from ._onset import _starts, estimate_noise, lab_onset
from ._read import LabCurve

__all__ = ["LOSSES", "LabFit", "compare", "fit", "predict"]

#: Robust losses of :func:`scipy.optimize.least_squares` that :func:`fit` accepts.
LOSSES = ("soft_l1", "huber", "cauchy", "arctan", "linear")



@dataclass(frozen=True, eq=False)
class LabFit:
    """The comparison of a lab curve with the model: fitted or predicted scales, quality.

    Attributes
    ----------
    time_scale_s, time_scale_s_err : float
        τ, lab seconds per etch-time unit, and its standard error.
    time_offset_s, time_offset_s_err : float
        t0 (s): the lab time of etch time 0, and its standard error.
    current_scale, current_scale_err : float
        a, lab current per model current, and its standard error.
    covariance : ndarray, shape (3, 3)
        Covariance of (τ, t0, a).  Errors and covariance are NaN for a
        prediction (:func:`compare`), whose scales are given, not fitted.
    r_squared : float
        1 − Σ(I_lab − I_model)² / Σ(I_lab − mean I_lab)².
    n_points : int
        Lab points compared.
    outside_band : tuple of (float, float)
        Lab time intervals (s, first and last point) where the lab curve
        lies outside the model's scaled spread band by more than
        ``noise_k`` times its noise, for at least ``min_run`` consecutive
        points.
    noise_A : float
        Robust estimate of the lab curve's noise standard deviation (A).
    lab_onset_s : float
        Where the lab current first rises clearly above its baseline (s).
    model_onset : float
        Etch time where the model's mean current leaves zero.
    n_beyond_model : int
        Lab points whose etch time lies outside the model's snapshot range
        (there the model is held at its end values).
    noise_k : float
        The band tolerance in lab-noise standard deviations.
    fitted : bool
        True for :func:`fit`, False for a prediction scored by :func:`compare`.
    loss, f_scale_A : str, float
        The robust loss and its soft margin (A).
    band : str
        What the spread band is.
    nfev : int
        Model evaluations of the fit.
    residuals_A : ndarray
        I_lab − I_model at the lab times (A).
    curve : LabCurve
    model : ModelCurve
    """

    time_scale_s: float
    time_scale_s_err: float
    time_offset_s: float
    time_offset_s_err: float
    current_scale: float
    current_scale_err: float
    covariance: np.ndarray = field(repr=False)
    r_squared: float
    n_points: int
    outside_band: tuple[tuple[float, float], ...]
    noise_A: float
    lab_onset_s: float
    model_onset: float
    n_beyond_model: int
    noise_k: float
    fitted: bool
    loss: str
    f_scale_A: float
    band: str
    nfev: int
    residuals_A: np.ndarray = field(repr=False)
    curve: LabCurve = field(repr=False)
    model: ModelCurve = field(repr=False)

    @property
    def scaled(self) -> ScaledModel:
        """The model on the lab's axes with these scales."""
        return ScaledModel(self.model, self.time_scale_s, self.time_offset_s,
                           self.current_scale)

    def to_dict(self) -> dict:
        """A JSON-ready summary (NaN becomes None)."""
        def num(x):
            x = float(x)
            return x if math.isfinite(x) else None

        return {
            "time_scale_s": num(self.time_scale_s),
            "time_scale_s_err": num(self.time_scale_s_err),
            "time_offset_s": num(self.time_offset_s),
            "time_offset_s_err": num(self.time_offset_s_err),
            "current_scale": num(self.current_scale),
            "current_scale_err": num(self.current_scale_err),
            "r_squared": num(self.r_squared),
            "n_points": int(self.n_points),
            "outside_band": [[num(a), num(b)] for a, b in self.outside_band],
            "noise_A": num(self.noise_A),
            "lab_onset_s": num(self.lab_onset_s),
            "model_onset": num(self.model_onset),
            "n_beyond_model": int(self.n_beyond_model),
            "noise_k": num(self.noise_k),
            "fitted": bool(self.fitted),
            "loss": self.loss,
            "f_scale_A": num(self.f_scale_A),
            "band": self.band,
            "covariance": [[num(c) for c in row] for row in np.asarray(self.covariance)],
            "lab_file": str(self.curve.source) if self.curve.source else None,
            "lab_columns": list(self.curve.columns),
            "lab_units": list(self.curve.units),
            "lab_rows_dropped": int(self.curve.n_dropped),
            "model_source": self.model.source,
            "model_runs": self.model.runs,
        }


def _loss_derivatives(loss: str, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ρ'(z) and ρ''(z) of scipy's robust losses, z = (r / f_scale)²."""
    if loss == "linear":
        return np.ones_like(z), np.zeros_like(z)
    if loss == "soft_l1":
        return (1 + z) ** -0.5, -0.5 * (1 + z) ** -1.5
    if loss == "huber":
        inner = z <= 1
        zs = np.where(inner, 1.0, z)
        return np.where(inner, 1.0, zs**-0.5), np.where(inner, 0.0, -0.5 * zs**-1.5)
    if loss == "cauchy":
        return 1 / (1 + z), -1 / (1 + z) ** 2
    return 1 / (1 + z**2), -2 * z / (1 + z**2) ** 2  # arctan


def _covariance(jm: np.ndarray, r: np.ndarray, loss: str, f_scale: float) -> np.ndarray:
    """Asymptotic covariance of an M-estimate (Huber 1981, Sec. 7.6).

    ψ(r) = r ρ'((r/f)²) is the influence of a residual and ψ'(r) = ρ' + 2 z ρ'';
    cov = [Σψ² / (n − p)] / [Σψ' / n]² · (JᵀJ)⁻¹, which for the linear
    loss is the least-squares s² (JᵀJ)⁻¹ with s² = Σr² / (n − p).
    """
    n, p = jm.shape
    z = (r / f_scale) ** 2
    d1, d2 = _loss_derivatives(loss, z)
    psi = r * d1
    dpsi = d1 + 2 * z * d2
    factor = (np.sum(psi**2) / (n - p)) / (np.mean(dpsi) ** 2)
    return factor * np.linalg.inv(jm.T @ jm)


# ------------------------------------------------------------------ assessment

def _intervals(time_s: np.ndarray, mask: np.ndarray,
               min_run: int = 1) -> tuple[tuple[float, float], ...]:
    """Maximal runs of at least ``min_run`` True in ``mask`` as (first time, last time)."""
    if not mask.any():
        return ()
    m = np.concatenate(([False], mask, [False])).astype(np.int8)
    edges = np.flatnonzero(np.diff(m))
    starts, ends = edges[::2], edges[1::2]
    return tuple((float(time_s[a]), float(time_s[b - 1]))
                 for a, b in zip(starts, ends, strict=True) if b - a >= min_run)


def _assess(curve: LabCurve, scaled: ScaledModel, noise: float, noise_k: float,
            min_run: int):
    t, i = curve.time_s, curve.current_A
    pred = scaled.current(t)
    resid = i - pred
    ss_res = float(np.sum(resid**2))
    ss_tot = float(np.sum((i - i.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")
    lo, hi = scaled.band(t)
    tol = noise_k * noise
    outside = (i < lo - tol) | (i > hi + tol)
    u = scaled.etch_time(t)
    beyond = int(np.count_nonzero((u < scaled.model.t[0]) | (u > scaled.model.t[-1])))
    resid.flags.writeable = False
    return resid, r2, _intervals(t, outside, min_run), beyond


def _check_common(curve, noise_k, min_run):
    if not isinstance(curve, LabCurve):
        raise ParameterError(f"curve: expected a LabCurve (condperc.labdata.read_curve), "
                             f"got {type(curve).__name__}")
    if isinstance(noise_k, bool) or not (np.isfinite(noise_k) and noise_k >= 0):
        raise ParameterError(f"noise_k: must be a non-negative number, got {noise_k!r}")
    if isinstance(min_run, bool) or not isinstance(min_run, (int, np.integer)) or min_run < 1:
        raise ParameterError(f"min_run: must be a positive integer, got {min_run!r}")


# ------------------------------------------------------------------ public entries

def fit(curve: LabCurve, model, *, loss: str = "soft_l1", band: str = "auto",
        band_k: float = 1.0, noise_k: float = 3.0, min_run: int = 2) -> LabFit:
    """Fit the model's mean current curve to a lab curve.

    Finds τ, t0 and a in I_lab(τ_lab) ≈ a · Ī((τ_lab − t0) / τ).

    Parameters
    ----------
    curve : LabCurve
        The lab curve (:func:`read_curve`).
    model : ModelCurve, ExperimentResult, path or table
        The model: a :class:`ModelCurve`, an experiment result, an output
        folder of ``condperc run``, or a table with columns ``t``,
        ``current_mean_A``, ``current_std_A`` (:func:`as_model`).
    loss : str
        Loss of :func:`scipy.optimize.least_squares` (default ``soft_l1``,
        robust against outlying points), one of :data:`LOSSES`.
    band : {"auto", "percentile", "std"}
        The model's spread band: 10–90 % of the runs if the per-run
        currents are known (``auto``), or mean ± ``band_k`` · std.
    band_k : float
        Width of the std band.
    noise_k : float
        A lab point is outside the band when it misses it by more than
        ``noise_k`` times the lab noise (the band is the spread of the
        arrays, the lab curve adds its own measurement noise).
    min_run : int
        Fewest consecutive points outside the band that count as leaving
        it (default 2: a single point beyond 3 σ is a glitch more often
        than not; with Gaussian noise 0.27 % of the points are).

    Returns
    -------
    LabFit

    Raises
    ------
    IllPosedFitError
        The model's mean current is zero everywhere, the lab curve has no
        clear onset, or the data do not determine the three scales (for
        instance when the lab curve covers none of the model's rise).
    ParameterError
        For a bad option.

    Notes
    -----
    The start is the match of two features: the lab onset (the current
    first exceeds its baseline by max(5 σ, 5 % of the rise), see
    :func:`lab_onset`) and the half rise, against the etch times where the
    model's mean crosses the same fractions of its own rise; the scale a
    starts as the ratio of the rises.  The fit runs from that start and
    from τ × 0.6 and τ × 1.7 (onset kept) and keeps the lowest cost.  The
    loss is soft at ``f_scale = 2 σ``, σ the lab noise from
    :func:`estimate_noise`.  Standard errors are the square roots of the
    diagonal of the covariance K · s² (JᵀJ)⁻¹: J is the Jacobian of the
    model at the solution (analytic, from the PCHIP interpolant's
    derivative), s² = Σ r² / (n − 3) the residual variance, and K the
    robust loss's correction (Huber 1981, Sec. 7.6), with s² K = [Σψ(r)² /
    (n − 3)] / [mean ψ'(r)]², ψ the loss's influence function; K = 1 for
    the linear loss, and about 1.1 for soft_l1 with Gaussian noise.  Each evaluation costs
    O(n) for n lab points; a fit takes a few dozen evaluations.

    The standard errors assume independent residuals, as for a lab curve
    that is the model plus white noise (what the tests check).  A real
    array is one draw from the ensemble: it deviates from the ensemble mean
    smoothly, by up to the spread band, so its residuals are correlated and
    the errors are lower bounds; ``outside_band`` says where the deviation
    exceeds what single arrays of the model show.  A lab current offset
    (a leakage baseline) is not part of the model: subtract it before
    fitting.

    Examples
    --------
    A SYNTHETIC curve with known scales (τ = 120 s, t0 = 60 s, a = 2.5):

    >>> import numpy as np
    >>> from condperc import labdata
    >>> model = labdata.demo_model()
    >>> curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
    ...                                 current_scale=2.5, noise_A=5e-5, rng=1,
    ...                                 times_s=np.linspace(0, 1800, 240))
    >>> result = labdata.fit(curve, model)
    >>> f"{result.time_scale_s:.1f} ± {result.time_scale_s_err:.1f} s"
    '118.9 ± 1.6 s'
    >>> abs(result.current_scale - 2.5) < 3 * result.current_scale_err
    True
    """
    from scipy.optimize import least_squares

    _check_common(curve, noise_k, min_run)
    if loss not in LOSSES:
        raise ParameterError(f"loss: must be one of {', '.join(LOSSES)}, got {loss!r}")
    model = as_model(model, band=band, band_k=band_k)
    if not np.any(model.mean_A != 0):
        raise IllPosedFitError(f"{model.source}: the model's mean current is zero at every "
                               "etch time (no run conducts); there is nothing to fit")
    t, i = curve.time_s, curve.current_A
    noise = estimate_noise(i)
    scale = float(np.max(np.abs(i)))
    if scale == 0:
        raise IllPosedFitError(f"{curve._name}: the lab current is zero everywhere")
    f_scale = max(2.0 * noise, 1e-9 * scale)

    def resid(x):
        tau, t0, a = x
        return (a * model.mean((t - t0) / tau) - i) / scale

    def jac(x):
        tau, t0, a = x
        u = (t - t0) / tau
        d = model.mean_derivative(u)
        return np.column_stack((-a * d * u / tau, -a * d / tau, model.mean(u))) / scale

    starts = _starts(curve, model, noise)
    lower = np.array([starts[0][0] * 1e-6, -np.inf, -np.inf])
    best = None
    nfev = 0
    for x0 in starts:
        res = least_squares(resid, x0, jac=jac, bounds=(lower, np.inf), loss=loss,
                            f_scale=f_scale / scale, x_scale="jac", method="trf")
        nfev += int(res.nfev)
        if best is None or res.cost < best.cost:
            best = res
    x = best.x
    r = resid(x)
    jm = jac(x)
    n = t.size
    sv = np.linalg.svd(jm, compute_uv=False)
    if sv[-1] <= 1e-10 * sv[0] or not np.all(np.isfinite(sv)):
        raise IllPosedFitError(
            f"{curve._name}: the lab curve does not determine τ, t0 and a (the fit ends "
            f"with the lab points at etch times {(t[0] - x[1]) / x[0]:.3g} to "
            f"{(t[-1] - x[1]) / x[0]:.3g}, where the model's curve is flat)")
    cov = _covariance(jm, r, loss, f_scale / scale)
    cov.flags.writeable = False
    err = np.sqrt(np.diag(cov))
    scaled = ScaledModel(model, x[0], x[1], x[2])
    residuals, r2, outside, beyond = _assess(curve, scaled, noise, noise_k, min_run)
    return LabFit(
        time_scale_s=float(x[0]), time_scale_s_err=float(err[0]),
        time_offset_s=float(x[1]), time_offset_s_err=float(err[1]),
        current_scale=float(x[2]), current_scale_err=float(err[2]), covariance=cov,
        r_squared=r2, n_points=n, outside_band=outside, noise_A=noise,
        lab_onset_s=lab_onset(curve, noise_A=noise), model_onset=model.onset,
        n_beyond_model=beyond, noise_k=float(noise_k), fitted=True, loss=loss,
        f_scale_A=f_scale, band=model.band, nfev=nfev, residuals_A=residuals, curve=curve,
        model=model)


def predict(model, *, etch_rate, time_offset_s: float = 0.0, current_scale: float = 1.0,
            v0: float | None = None, band: str = "auto", band_k: float = 1.0) -> ScaledModel:
    """The model's I–t curve in real time, from a known etch rate (no fit).

    One etch-time unit exposes ``v0`` of wire; an etch that removes the
    template at ``etch_rate`` takes τ = v0 / etch_rate seconds for it.

    Parameters
    ----------
    model : ModelCurve, ExperimentResult, path or table
        As for :func:`fit`.
    etch_rate : float or str
        The etch rate, in m/s, or a string with units (``"2 nm/s"``).
    time_offset_s : float
        t0 (s): the lab time at which the etch starts (default 0).
    current_scale : float
        a (default 1: the model's own bias and resistances).
    v0 : float, optional
        Exposed length per etch-time unit (m); default the model's (from
        its parameters).

    Returns
    -------
    ScaledModel
        ``.current(time_s)`` and ``.band(time_s)`` give the predicted curve.

    Raises
    ------
    ParameterError
        A non-positive etch rate, or no ``v0`` known.

    Examples
    --------
    >>> from condperc import labdata
    >>> scaled = labdata.predict(labdata.demo_model(), etch_rate="2 nm/s", v0="50 nm")
    >>> round(scaled.time_scale_s, 9)  # 50 nm per etch-time unit at 2 nm/s
    25.0
    >>> [round(t, 6) for t in scaled.time_range_s]  # snapshots 1 and 13, in lab seconds
    [25.0, 325.0]
    """
    from ..units import to_si

    rate = to_si(etch_rate, "m/s", name="etch_rate")
    if not (math.isfinite(rate) and rate > 0):
        raise ParameterError(f"etch_rate: must be positive, got {etch_rate!r}")
    model = as_model(model, band=band, band_k=band_k)
    v0 = model.v0 if v0 is None else to_si(v0, "m", name="v0")
    if v0 is None:
        raise ParameterError(f"v0: {model.source} does not record v0 (no params.toml); "
                             "give v0 (m per etch-time unit)")
    if not (math.isfinite(v0) and v0 > 0):
        raise ParameterError(f"v0: must be positive, got {v0!r}")
    return ScaledModel(model, v0 / rate, time_offset_s, current_scale)


def compare(curve: LabCurve, scaled: ScaledModel, *, noise_k: float = 3.0,
            min_run: int = 2) -> LabFit:
    """Score a fixed model curve (from :func:`predict`) against a lab curve.

    Returns a :class:`LabFit` with ``fitted=False``: the given scales, NaN
    errors, and R², the band exits and the residuals as for :func:`fit`.
    """
    _check_common(curve, noise_k, min_run)
    if not isinstance(scaled, ScaledModel):
        raise ParameterError(f"scaled: expected a ScaledModel (condperc.labdata.predict), "
                             f"got {type(scaled).__name__}")
    noise = estimate_noise(curve.current_A)
    try:
        onset = lab_onset(curve, noise_A=noise)
    except IllPosedFitError:
        onset = float("nan")
    residuals, r2, outside, beyond = _assess(curve, scaled, noise, noise_k, min_run)
    nan = float("nan")
    cov = np.full((3, 3), nan)
    cov.flags.writeable = False
    return LabFit(
        time_scale_s=scaled.time_scale_s, time_scale_s_err=nan,
        time_offset_s=scaled.time_offset_s, time_offset_s_err=nan,
        current_scale=scaled.current_scale, current_scale_err=nan, covariance=cov,
        r_squared=r2, n_points=curve.n_points, outside_band=outside, noise_A=noise,
        lab_onset_s=onset, model_onset=scaled.model.onset, n_beyond_model=beyond,
        noise_k=float(noise_k), fitted=False, loss="none", f_scale_A=nan,
        band=scaled.model.band, nfev=0, residuals_A=residuals, curve=curve,
        model=scaled.model)
