"""Where a lab curve starts to rise, how noisy it is, and where a fit should start.

The onset of conduction is the one feature that a lab curve and the
model's curve share without any scale: before it the current is the
baseline (zero for the model), after it the current rises.  Matching the
onset and the half rise of the two curves gives the starting point of the
fit of τ, t0 and a.
"""

from __future__ import annotations

import math

import numpy as np

from .._errors import IllPosedFitError
from ._curve import LabCurve
from ._model import ModelCurve

__all__ = ["estimate_noise", "lab_onset"]

# Onset threshold: the lab current has risen clearly above its baseline once
# it exceeds it by the larger of _ONSET_SIGMAS noise standard deviations and
# _ONSET_FRACTION of the total rise, for _PERSIST points in a row.
_ONSET_SIGMAS = 5.0
_ONSET_FRACTION = 0.05
_PERSIST = 3


def estimate_noise(current_A) -> float:
    """Robust noise standard deviation of a sampled curve (A).

    From the second differences d_k = I_{k+1} − 2 I_k + I_{k−1}, which
    remove any locally linear signal and have variance 6 σ² for white
    noise: σ = 1.4826 · MAD(d) / √6.  O(n log n).

    Parameters
    ----------
    current_A : array_like
        The sampled current (A), evenly spaced or nearly.

    Returns
    -------
    float
        sigma (A).

    Raises
    ------
    IllPosedFitError
        With fewer than 3 points.

    See Also
    --------
    lab_onset : Uses it for the baseline's noise.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc import labdata
    >>> noise = np.random.default_rng(0).normal(0, 1e-9, 4000)
    >>> round(labdata.estimate_noise(np.linspace(0, 1e-6, 4000) + noise) * 1e9, 1)
    1.0
    """
    i = np.asarray(current_A, dtype=float)
    if i.size < 3:
        return 0.0
    d = np.diff(i, 2)
    mad = np.median(np.abs(d - np.median(d)))
    return float(1.482602218505602 * mad / math.sqrt(6.0))


def _first_persistent(mask: np.ndarray, run: int = _PERSIST) -> int | None:
    """First index from which ``run`` consecutive entries of ``mask`` are True."""
    run = min(run, mask.size)
    if run == 0:
        return None
    ok = np.convolve(mask.astype(int), np.ones(run, dtype=int), mode="valid") == run
    idx = np.flatnonzero(ok)
    return int(idx[0]) if idx.size else None


def _rise(curve: LabCurve, noise: float):
    """Baseline, polarity, total rise and onset threshold of a lab curve."""
    i = curve.current_A
    m = max(3, i.size // 10)
    base = float(np.median(i[:m]))
    up = float(np.quantile(i, 0.98)) - base
    down = base - float(np.quantile(i, 0.02))
    sign = 1.0 if up >= down else -1.0
    rise = max(up, down)
    thr = max(_ONSET_SIGMAS * noise, _ONSET_FRACTION * rise)
    return base, sign, rise, thr


def lab_onset(curve: LabCurve, *, noise_A: float | None = None) -> float:
    """Lab time (s) where the current first rises clearly above its baseline.

    The baseline is the median of the first tenth of the points (at least
    3); the current has risen clearly once it exceeds the baseline by
    max(5 σ, 5 % of the total rise) for 3 points in a row (σ from
    :func:`estimate_noise`).  A falling curve (reversed polarity) is
    treated alike.

    Raises
    ------
    IllPosedFitError
        If the curve never rises clearly above its baseline.

    Parameters
    ----------
    curve : LabCurve
        The measured curve.
    noise_A : float, optional
        The noise deviation (default: :func:`estimate_noise`).

    Returns
    -------
    float
        The onset time (s).

    See Also
    --------
    estimate_noise : The noise it compares with.
    condperc.scaling.fit_onset : The model's onset.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc import labdata
    >>> model = labdata.demo_model()
    >>> curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
    ...                                 noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    >>> 400 < labdata.lab_onset(curve) < 1000
    True
    """
    noise = estimate_noise(curve.current_A) if noise_A is None else float(noise_A)
    base, sign, rise, thr = _rise(curve, noise)
    k = _first_persistent(sign * (curve.current_A - base) > thr) if rise > thr else None
    if k is None:
        raise IllPosedFitError(
            f"{curve._name}: the lab current never rises clearly above its baseline "
            f"(rise {rise:.3g} A, noise {noise:.3g} A); there is no onset to fit")
    return float(curve.time_s[k])


def _starts(curve: LabCurve, model: ModelCurve, noise: float, *,
            time_scale_s: float | None = None,
            time_offset_s: float | None = None) -> list[np.ndarray]:
    """Starting points (τ, t0, a) from matching the onset and the half rise.

    A given ``time_scale_s`` or ``time_offset_s`` is kept as it is (the fit
    holds it fixed); the other values are matched to the lab onset with it.
    """
    t, i = curve.time_s, curve.current_A
    base, sign, rise, thr = _rise(curve, noise)
    k1 = _first_persistent(sign * (i - base) > thr) if rise > thr else None
    if k1 is None:
        lab_onset(curve, noise_A=noise)  # raises the error that says why
    k2 = _first_persistent(sign * (i - base) > max(0.5 * rise, thr))
    k2 = k1 if k2 is None else k2
    u = np.linspace(model.t[0], model.t[-1], 4001)
    dev = model.mean(u) - model.mean(u[0])
    msign = 1.0 if dev.max() >= -dev.min() else -1.0  # a model at negative bias falls
    dev = msign * dev
    mrise = float(dev.max())
    frac = thr / rise
    u1 = float(u[np.argmax(dev > frac * mrise)])
    u2 = float(u[np.argmax(dev > max(0.5, frac) * mrise)])
    t1, t2 = float(t[k1]), float(t[k2])
    span_model = model.t[-1] - model.t[0]
    if u2 > u1 and t2 > t1:
        tau = (t2 - t1) / (u2 - u1)
    else:
        tau = (t[-1] - t1) / max(model.t[-1] - u1, 0.5 * span_model)
    tau = max(tau, (t[-1] - t[0]) / (100.0 * span_model))
    a = sign * msign * rise / mrise
    if time_scale_s is not None and time_offset_s is not None:
        return [np.array([time_scale_s, time_offset_s, a])]
    if time_scale_s is not None:
        return [np.array([time_scale_s, t1 - time_scale_s * u1, a])]
    if time_offset_s is not None and u1 > 0 and t1 > time_offset_s:
        tau = (t1 - time_offset_s) / u1  # the onset where the model's is, from the given t0
    if time_offset_s is not None:
        return [np.array([tau * f, time_offset_s, a]) for f in (1.0, 0.6, 1.7)]
    return [np.array([tau * f, t1 - tau * f * u1, a]) for f in (1.0, 0.6, 1.7)]
