"""Measured current-versus-time curves, compared with the model.

The etching experiment records the current across the array while the
alumina template is etched.  This package reads such a curve, puts the
model's ensemble curve on the lab's axes and says how well it fits.

Reading
    :func:`read_curve` -> :class:`LabCurve` (times, currents and, when
    asked, voltages in SI, sorted, with the source's columns and units;
    timestamps and Excel serial days as seconds from the earliest row);
    :class:`LabDataWarning` when rows had to be sorted or dropped (an
    instrument's overflow marker, :data:`OVERFLOW_MARKERS`), and
    :class:`AssumedUnitWarning` when a column has no unit;
    :data:`MIN_POINTS`.
The model's curve
    :class:`ModelCurve` (mean current and spread band of an ensemble
    against etch time, PCHIP-interpolated; from an experiment result, an
    output folder or a summary table), :func:`as_model`;
    :class:`ScaledModel`, the curve on lab axes,
    I(τ_lab) = a · Ī((τ_lab − t0) / τ).
Fitting and predicting
    :func:`fit` (robust least squares for τ, t0, a, on the current or the
    conductance I/V, τ optionally fixed by an etch rate) -> :class:`LabFit`;
    :class:`PoorFitError` when R² < :data:`MIN_R_SQUARED` or a relative
    error exceeds :data:`MAX_RELATIVE_ERROR`;
    :func:`predict` (τ = v0 / etch rate, no fit) -> :class:`ScaledModel`;
    :func:`compare` scores a prediction against a lab curve;
    :func:`lab_onset`, :func:`estimate_noise`;
    :func:`fit_background` adds a constant leakage current I_bg to the fit
    -> :class:`BackgroundFit`.
Figures
    :func:`plot_overlay` (lab curve, model and band),
    :func:`plot_residuals`, :func:`save_figures`.
Synthetic curves (known answers; never a measurement)
    :func:`synthetic_curve` (marked SYNTHETIC), :func:`write_curve`,
    :func:`demo_model` (a made-up model curve, not from the mechanics).
"""

from ._background import BackgroundFit, fit_background
from ._fit import (
    LOSSES,
    MAX_RELATIVE_ERROR,
    MIN_R_SQUARED,
    QUANTITIES,
    LabFit,
    PoorFitError,
    compare,
    fit,
    predict,
)
from ._model import ModelCurve, ScaledModel, as_model
from ._onset import estimate_noise, lab_onset
from ._plot import plot_overlay, plot_residuals, save_figures
from ._read import (
    CURRENT_NAMES,
    EXCEL_DAYS,
    MIN_POINTS,
    OVERFLOW_MARKERS,
    TIME_NAMES,
    VOLTAGE_NAMES,
    AssumedUnitWarning,
    LabCurve,
    LabDataWarning,
    read_curve,
)
from ._synthetic import SYNTHETIC_NOTE, demo_model, synthetic_curve, write_curve

__all__ = [
    "CURRENT_NAMES",
    "EXCEL_DAYS",
    "LOSSES",
    "MAX_RELATIVE_ERROR",
    "MIN_POINTS",
    "MIN_R_SQUARED",
    "OVERFLOW_MARKERS",
    "QUANTITIES",
    "SYNTHETIC_NOTE",
    "TIME_NAMES",
    "VOLTAGE_NAMES",
    "AssumedUnitWarning",
    "BackgroundFit",
    "LabCurve",
    "LabDataWarning",
    "LabFit",
    "ModelCurve",
    "PoorFitError",
    "ScaledModel",
    "as_model",
    "compare",
    "demo_model",
    "estimate_noise",
    "fit",
    "fit_background",
    "lab_onset",
    "plot_overlay",
    "plot_residuals",
    "predict",
    "read_curve",
    "save_figures",
    "synthetic_curve",
    "write_curve",
]
