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

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from .._deprecation import warn_deprecated
from .._errors import IllPosedFitError, ParameterError
from ..units import to_si
from ._curve import LabCurve
from ._model import ModelCurve, ScaledModel, as_model
from ._onset import _starts, estimate_noise, lab_onset

__all__ = ["LOSSES", "MAX_RELATIVE_ERROR", "MIN_R_SQUARED", "QUANTITIES", "LabFit",
           "PoorFitError", "compare", "fit", "predict"]

#: Robust losses of :func:`scipy.optimize.least_squares` that :func:`fit` accepts.
LOSSES = ("soft_l1", "huber", "cauchy", "arctan", "linear")
#: What :func:`fit` can compare: the current, or the conductance G = I/V.
QUANTITIES = ("current", "conductance")
#: A fit explaining less than half the lab curve's variance is no result.
MIN_R_SQUARED = 0.5
#: A fitted τ or a whose standard error exceeds its value is not determined.
MAX_RELATIVE_ERROR = 1.0
#: Most lab points each start of the fit uses: a longer curve is thinned to every
#: k-th point for the starts, and the best start is then polished on every point.
MAX_START_POINTS = 20_000
_NAMES = ("time_scale_s", "time_offset_s", "current_scale")
_SYMBOLS = {"time_scale_s": "tau", "time_offset_s": "t0", "current_scale": "a"}


class PoorFitError(IllPosedFitError):
    """A fit converged but fails the quality checks; ``.result`` is the :class:`LabFit`.

    The result is kept so that it can be inspected (its figures drawn), never
    reported as a result.

    See Also
    --------
    fit : Raises it with ``check=True``.
    MIN_R_SQUARED, MAX_RELATIVE_ERROR : The thresholds.

    Examples
    --------
    >>> import condperc as cp
    >>> from condperc import labdata
    >>> issubclass(labdata.PoorFitError, cp.IllPosedFitError)
    True
    """

    def __init__(self, message: str, result: LabFit):
        super().__init__(message)
        self.result = result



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
        The lab curve compared.  For a conductance fit, its currents are
        I_lab · V_model / V_lab: the lab conductance G = I/V times the
        model's bias, on the axes of the model's current.
    model : ModelCurve
    quantity : {"current", "conductance"}
        What was compared: I_lab with a · Ī, or G_lab = I/V with a · Ḡ
        (then a is the ratio of conductances and the bias drops out).
    fixed : tuple of str
        The scales held fixed instead of fitted (``"time_scale_s"`` from an
        etch rate, ``"time_offset_s"``); their errors are NaN.
    lab_bias_V, model_bias_V : float or None
        The lab's bias (the median of its voltage column, or as given) and
        the model's, when known.
    failure : str or None
        Why the fit fails the quality checks (R² < :data:`MIN_R_SQUARED`; a
        relative standard error of τ or a above :data:`MAX_RELATIVE_ERROR`;
        or no model value strictly inside the range the lab points map to,
        so that only the interpolation between two model times was
        fitted), else None.  :func:`fit` raises
        :class:`PoorFitError` for such a fit unless ``check=False``.

    See Also
    --------
    fit, compare : Make one.
    save_figures : Its figures.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc import labdata
    >>> model = labdata.demo_model()
    >>> curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
    ...                                 noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    >>> result = labdata.fit(curve, model)
    >>> result.fitted, round(result.r_squared, 2)
    (True, 0.99)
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
    quantity: str = "current"
    fixed: tuple[str, ...] = ()
    lab_bias_V: float | None = None
    model_bias_V: float | None = None
    failure: str | None = None

    def __repr__(self) -> str:
        """One line: fitted or predicted, the scales and R²."""
        kind = "fitted" if self.fitted else "predicted"
        return (f"LabFit({kind}, tau = {self.time_scale_s:.4g} s, t0 = {self.time_offset_s:.4g} s, "
                f"a = {self.current_scale:.4g}, R² = {self.r_squared:.3f}, {self.n_points} points)")

    @property
    def ok(self) -> bool:
        """True when the fit passes the quality checks (``failure`` is None)."""
        return self.failure is None

    @property
    def parallel_arrays(self) -> float | None:
        """How many model arrays in parallel carry the lab's current (or conductance).

        A macroscopic sample holds far more wires than the model's
        rows x cols array; side by side between the same electrodes, N
        arrays conduct N times one array.  For a conductance fit N = a; for
        a current fit N = a · V_model / V_lab when the lab bias is known,
        else a (the same bias assumed).  A sample longer than the model
        between its electrodes needs more arrays than this (arrays in
        series divide the conductance).  None if a is not positive.
        """
        a = self.current_scale
        if not (math.isfinite(a) and a > 0):
            return None
        if self.quantity == "current" and self.lab_bias_V and self.model_bias_V:
            return a * self.model_bias_V / self.lab_bias_V
        return a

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
            "model_etch_rate_m_s": self.model.etch_rate,
            "model_seconds_per_t": (self.model.v0 / self.model.etch_rate
                                    if self.model.etch_rate and self.model.v0 else None),
            "model_times": int(self.model.t.size),
            "model_rows": self.model.rows,
            "model_cols": self.model.cols,
            "quantity": self.quantity,
            "fixed": list(self.fixed),
            "lab_bias_V": None if self.lab_bias_V is None else num(self.lab_bias_V),
            "model_bias_V": None if self.model_bias_V is None else num(self.model_bias_V),
            "parallel_arrays": (None if self.parallel_arrays is None
                                else num(self.parallel_arrays)),
            "ok": self.ok,
            "failure": self.failure,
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
        band_k: float = 1.0, noise_k: float = 3.0, min_run: int = 2,
        quantity: str = "current", bias_voltage=None, etch_rate=None,
        time_scale_s: float | None = None, time_offset_s: float | None = None,
        check: bool = True, bias_V=None) -> LabFit:
    """Fit the model's mean current (or conductance) curve to a lab curve.

    Finds τ, t0 and a in I_lab(τ_lab) ≈ a · Ī((τ_lab − t0) / τ), or in
    G_lab(τ_lab) ≈ a · Ḡ((τ_lab − t0) / τ) with G = I/V; any of τ and t0
    may be held fixed.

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
    quantity : {"current", "conductance"}
        ``"conductance"`` compares G_lab = I/V, V from the curve's voltage
        column (``read_curve(..., voltage_col="auto")``) or ``bias_voltage``,
        with the model's Ḡ = Ī / V_model: the bias drops out and a is the
        ratio of conductances.
    bias_voltage : float or str, optional
        The lab's bias (V, or a string with units): for a conductance fit
        without a voltage column, and to turn a current scale into a number
        of parallel arrays.  Default: the median of the curve's voltage
        column, if it has one.
    bias_V : float or str, optional
        Deprecated alias of ``bias_voltage``.
    etch_rate : float or str, optional
        A known etch rate (m/s, or ``"2 nm/s"``): holds τ = v0 / etch_rate
        fixed (v0 from the model's parameters) and fits t0 and a.
    time_scale_s, time_offset_s : float, optional
        Hold τ (s per etch-time unit) or t0 (s) fixed at this value.
    check : bool
        Raise :class:`PoorFitError` (default) when the fit fails the
        quality checks; with False, return it with ``failure`` set.

    Returns
    -------
    LabFit

    Raises
    ------
    PoorFitError
        R² < :data:`MIN_R_SQUARED` (the model does not describe the curve),
        the standard error of τ or a exceeds :data:`MAX_RELATIVE_ERROR`
        times its value (the data do not determine it), or the lab's whole
        range maps between two adjacent model values (only the
        interpolation was fitted).  ``.result`` holds
        the fit for inspection.
    IllPosedFitError
        The model's mean current is zero everywhere, the lab curve has no
        clear onset, or the data do not determine the scales (for
        instance when the lab curve covers none of the model's rise); for a
        conductance fit, no voltage, a zero voltage, or no model bias.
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
    derivative), s² = Σ r² / (n − p) the residual variance (p free
    scales), and K the robust loss's correction (Huber 1981, Sec. 7.6),
    with s² K = [Σψ(r)² / (n − p)] / [mean ψ'(r)]², ψ the loss's influence
    function; K = 1 for the linear loss, and about 1.1 for soft_l1 with
    Gaussian noise.  Each evaluation costs O(n) for n lab points; a fit
    takes a few dozen evaluations.

    A conductance fit is the current fit of I_lab · V_model / V_lab
    (point by point when the voltage column varies): multiplying G_lab =
    a · Ḡ by V_model gives it, with the same a, τ, t0 and R².

    The standard errors assume independent residuals, as for a lab curve
    that is the model plus white noise (what the tests check).  A real
    array is one draw from the ensemble: it deviates from the ensemble mean
    smoothly, by up to the spread band, so its residuals are correlated and
    the errors are lower bounds; ``outside_band`` says where the deviation
    exceeds what single arrays of the model show.  A lab current offset
    (a leakage baseline) is not part of this fit: :func:`fit_background`
    fits it as a fourth parameter.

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

    With τ known (50 nm per etch-time unit at 50/120 nm/s), t0 and a are fitted:
    >>> held = labdata.fit(curve, model, time_scale_s=120.0)
    >>> held.fixed, abs(held.current_scale - 2.5) < 3 * held.current_scale_err
    (('time_scale_s',), True)

    See Also
    --------
    predict, compare : No fit: the scales from a known etch rate.
    fit_background : The same with a leakage current.
    """
    from scipy.optimize import least_squares  # lazy: keeps `import condperc` fast

    _check_common(curve, noise_k, min_run)
    if loss not in LOSSES:
        raise ParameterError(f"loss: must be one of {', '.join(LOSSES)}, got {loss!r}")
    if quantity not in QUANTITIES:
        raise ParameterError(f"quantity: must be one of {', '.join(QUANTITIES)}, "
                             f"got {quantity!r}")
    if not isinstance(check, bool):
        raise ParameterError(f"check: must be True or False, got {check!r}")
    if bias_V is not None:
        warn_deprecated("labdata.fit(bias_V=...)", "labdata.fit(bias_voltage=...)")
        bias_voltage = bias_V
    lab_bias = None
    if bias_voltage is not None:
        lab_bias = to_si(bias_voltage, "V", name="bias_voltage")
        if not (math.isfinite(lab_bias) and lab_bias != 0):
            raise ParameterError("bias_voltage: must be a finite non-zero voltage, got "
                                 f"{bias_voltage!r}")
    model = as_model(model, band=band, band_k=band_k)
    fixed_values = _fixed_scales(model, etch_rate, time_scale_s, time_offset_s)
    if not np.any(model.mean_A != 0):
        raise IllPosedFitError(f"{model.source}: the model's mean current is zero at every "
                               "etch time (no run conducts); there is nothing to fit")
    if lab_bias is None and curve.voltage_V is not None:
        lab_bias = float(np.median(curve.voltage_V))
    if quantity == "conductance":
        curve = _at_model_bias(curve, model, lab_bias if bias_voltage is not None else None)
    t, i = curve.time_s, curve.current_A
    noise = estimate_noise(i)
    scale = float(np.max(np.abs(i)))
    if scale == 0:
        raise IllPosedFitError(f"{curve._name}: the lab current is zero everywhere")
    f_scale = max(2.0 * noise, 1e-9 * scale)

    starts = _starts(curve, model, noise, time_scale_s=fixed_values.get("time_scale_s"),
                     time_offset_s=fixed_values.get("time_offset_s"))
    free = np.array([name not in fixed_values for name in _NAMES])
    full = np.array(starts[0], dtype=float)

    def expand(xf):
        x = full.copy()
        x[free] = xf
        return x

    def residuals_of(t, i):
        def resid(xf):
            tau, t0, a = expand(xf)
            return (a * model.mean((t - t0) / tau) - i) / scale

        def jac(xf):
            tau, t0, a = expand(xf)
            u = (t - t0) / tau
            d = model.mean_derivative(u)
            jm = np.column_stack((-a * d * u / tau, -a * d / tau, model.mean(u))) / scale
            return jm[:, free]

        return resid, jac

    lower = np.array([starts[0][0] * 1e-6, -np.inf, -np.inf])[free]

    def solve(x0, resid, jac):
        return least_squares(resid, np.asarray(x0, dtype=float)[free], jac=jac,
                             bounds=(lower, np.inf), loss=loss, f_scale=f_scale / scale,
                             x_scale="jac", method="trf")

    # a long curve: the starts on every k-th point, the best one polished on all of them
    every = -(-t.size // MAX_START_POINTS)
    resid, jac = residuals_of(t, i)
    best = None
    nfev = 0
    for x0 in starts:
        res = solve(x0, *residuals_of(t[::every], i[::every])) if every > 1 else solve(
            x0, resid, jac)
        nfev += int(res.nfev)
        if best is None or res.cost < best.cost:
            best = res
    if every > 1:
        best = solve(expand(best.x), resid, jac)
        nfev += int(best.nfev)
    x = expand(best.x)
    r = resid(best.x)
    jm = jac(best.x)
    n = t.size
    sv = np.linalg.svd(jm, compute_uv=False)
    if sv[-1] <= 1e-10 * sv[0] or not np.all(np.isfinite(sv)):
        what = ", ".join(_SYMBOLS[k] for k, f in zip(_NAMES, free, strict=True) if f)
        raise IllPosedFitError(
            f"{curve._name}: the lab curve does not determine {what} (the fit ends "
            f"with the lab points at etch times {(t[0] - x[1]) / x[0]:.3g} to "
            f"{(t[-1] - x[1]) / x[0]:.3g}, where the model's curve is flat)")
    cov = np.full((3, 3), np.nan)
    cov[np.ix_(free, free)] = _covariance(jm, r, loss, f_scale / scale)
    cov.flags.writeable = False
    err = np.sqrt(np.diag(cov))
    scaled = ScaledModel(model, x[0], x[1], x[2])
    residuals, r2, outside, beyond = _assess(curve, scaled, noise, noise_k, min_run)
    result = LabFit(
        time_scale_s=float(x[0]), time_scale_s_err=float(err[0]),
        time_offset_s=float(x[1]), time_offset_s_err=float(err[1]),
        current_scale=float(x[2]), current_scale_err=float(err[2]), covariance=cov,
        r_squared=r2, n_points=n, outside_band=outside, noise_A=noise,
        lab_onset_s=lab_onset(curve, noise_A=noise), model_onset=model.onset,
        n_beyond_model=beyond, noise_k=float(noise_k), fitted=True, loss=loss,
        f_scale_A=f_scale, band=model.band, nfev=nfev, residuals_A=residuals, curve=curve,
        model=model, quantity=quantity, fixed=tuple(k for k in _NAMES if k in fixed_values),
        lab_bias_V=lab_bias, model_bias_V=model.bias_voltage,
        failure=_failure(r2, x, err, free, _unresolved(curve, model, x)))
    if check and result.failure is not None:
        raise PoorFitError(f"{curve._name}: the fit failed: {result.failure}", result)
    return result


def _fixed_scales(model: ModelCurve, etch_rate, time_scale_s, time_offset_s) -> dict:
    """The scales held fixed, by name, checked."""
    fixed = {}
    if etch_rate is not None and time_scale_s is not None:
        raise ParameterError("etch_rate: give either etch_rate or time_scale_s, not both")
    if etch_rate is not None:
        time_scale_s = predict(model, etch_rate=etch_rate).time_scale_s
    for name, value in (("time_scale_s", time_scale_s), ("time_offset_s", time_offset_s)):
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) \
                or not math.isfinite(value):
            raise ParameterError(f"{name}: must be a finite number, got {value!r}")
        if name == "time_scale_s" and value <= 0:
            raise ParameterError(f"time_scale_s: must be positive, got {value!r}")
        fixed[name] = float(value)
    return fixed


def _unresolved(curve: LabCurve, model: ModelCurve, x: np.ndarray) -> str | None:
    """Why the model's own values do not shape the fit, or None.

    The lab points map to etch times u0..u1.  If no model etch time inside
    that range has a mean strictly between the means at u0 and u1, the
    lab's whole rise falls between two adjacent model values, and what is
    fitted is the interpolation between them, not the model (a step of a
    few-run ensemble can imitate any rise that way).
    """
    tau, t0 = x[0], x[1]
    u0, u1 = (curve.time_s[0] - t0) / tau, (curve.time_s[-1] - t0) / tau
    knots = model.t[(model.t > u0) & (model.t < u1)]
    m0, m1 = float(model.mean(u0)), float(model.mean(u1))
    lo, hi = min(m0, m1), max(m0, m1)
    tol = 1e-9 * (hi - lo)
    values = model.mean(knots)
    if np.any((values > lo + tol) & (values < hi - tol)):
        return None
    below = model.t[model.t <= max(u0, model.t[0])]
    above = model.t[model.t >= min(u1, model.t[-1])]
    left = float(below[-1]) if below.size else float(model.t[0])
    right = float(above[0]) if above.size else float(model.t[-1])
    return (f"the lab curve maps to etch times {u0:.4g} to {u1:.4g}, where the model has "
            f"no value between its ends (next model times {left:.4g} and {right:.4g}): the "
            "fit follows the interpolation, not the model (more runs or finer times "
            "resolve it)")


def _failure(r2: float, x: np.ndarray, err: np.ndarray, free: np.ndarray,
             unresolved: str | None = None) -> str | None:
    """Why a fit is no result, in one line, or None."""
    reasons = [unresolved] if unresolved else []
    if not r2 >= MIN_R_SQUARED:
        reasons.append(f"R^2 = {r2:.3g} < {MIN_R_SQUARED:g}, the model does not describe "
                       "the curve")
    for k in (0, 2):  # tau and a; t0's relative error depends on where time starts
        if not free[k]:
            continue
        rel = err[k] / abs(x[k]) if x[k] != 0 else math.inf
        if not rel <= MAX_RELATIVE_ERROR:
            reasons.append(f"{_SYMBOLS[_NAMES[k]]} = {x[k]:.4g} ± {err[k]:.2g} (relative "
                           f"error {rel:.3g} > {MAX_RELATIVE_ERROR:g}), not determined by "
                           "the data")
    return "; ".join(reasons) or None


def _at_model_bias(curve: LabCurve, model: ModelCurve, bias_V: float | None) -> LabCurve:
    """The lab conductance I/V times the model's bias: G_lab on the model's current axis."""

    if model.bias_voltage is None:
        raise IllPosedFitError(f"{model.source}: the model's bias is unknown (no "
                               "params.toml); a conductance fit needs it")
    if bias_V is not None:
        volts = np.full(curve.n_points, float(bias_V))
        how = f"I / {bias_V:g} V"
    elif curve.voltage_V is not None:
        volts = curve.voltage_V
        how = f"I / V (column {curve.voltage_column!r})"
    else:
        raise IllPosedFitError(f"{curve._name}: a conductance fit needs the voltage: a "
                               "voltage column or the bias")
    zero = np.flatnonzero(volts == 0)
    if zero.size:
        raise IllPosedFitError(f"{curve._name}: the voltage is 0 at {zero.size} points "
                               f"(first at t = {curve.time_s[zero[0]]:.6g} s), where G = I/V "
                               "is undefined")
    note = (f"conductance: G = {how}, compared as G x {model.bias_voltage:g} V "
            "(the model's bias)")
    return dataclasses.replace(curve, current_A=curve.current_A * model.bias_voltage / volts,
                               notes=(*curve.notes, note))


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

    See Also
    --------
    compare : Scores the prediction against a lab curve.
    fit : Fits the scales instead.
    """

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
    errors, and R², the band exits and the residuals as for :func:`fit`;
    ``failure`` says so when R² < :data:`MIN_R_SQUARED` (nothing is
    raised: scoring a prediction is the point).

    Parameters
    ----------
    curve : LabCurve
        The measured curve.
    scaled : ScaledModel
        The model on lab axes, from :func:`predict`.
    noise_k : float, optional
        Residuals within ``noise_k`` noise deviations count as inside the band.
    min_run : int, optional
        Points in a row outside the band that count as leaving it.

    Returns
    -------
    LabFit
        With ``fitted=False``.

    Raises
    ------
    ParameterError
        For bad options.

    See Also
    --------
    predict : Makes ``scaled``.
    fit : Fits the scales instead.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc import labdata
    >>> model = labdata.demo_model()
    >>> curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
    ...                                 noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    >>> scaled = labdata.predict(model, etch_rate=f"{50 / 120} nm/s", v0="50 nm",
    ...                          time_offset_s=60.0)
    >>> scored = labdata.compare(curve, scaled)
    >>> scored.fitted, round(scored.r_squared, 2)
    (False, 0.99)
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
        model=scaled.model, fixed=_NAMES,
        lab_bias_V=None if curve.voltage_V is None else float(np.median(curve.voltage_V)),
        model_bias_V=scaled.model.bias_voltage,
        failure=_failure(r2, np.zeros(3), cov.diagonal(), np.zeros(3, dtype=bool)))
