"""Synthetic curves with known answers: the gallery that tests, docs and examples share.

Nothing here is a measurement.  :func:`synthetic_curve` makes a "lab" curve
from a model curve with chosen scales and noise, and marks it SYNTHETIC in
its comments (and so in any file :func:`write_curve` writes and in the
figures).  :func:`demo_model` is a made-up model curve of the right shape
for when no experiment has been run.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .._errors import InputFileError, ParameterError
from .._io import atomic_write_text as atomic_write
from ._curve import LabCurve, _factor
from ._model import ModelCurve, ScaledModel

__all__ = ["SYNTHETIC_NOTE", "demo_model", "synthetic_curve", "write_curve"]

#: The first comment line of every synthetic curve.
SYNTHETIC_NOTE = "SYNTHETIC data: made from the condperc model with added noise, not a measurement"


def demo_model(*, onset: float = 4.0, width: float = 3.0, saturation_A: float = 1e-3,
               relative_spread: float = 0.3, times=None) -> ModelCurve:
    """A made-up model curve, NOT computed by the mechanics: a known shape for tests and demos.

    The mean current is zero up to ``onset`` and then
    ``saturation_A · x² / (1 + x²)`` with ``x = (t − onset) / width``: a
    rise that saturates, as the conductance of an array that ends up fully
    connected does.  Its spread band is mean ± ``relative_spread`` · mean.
    Default snapshot times are the paper's ``1, 2, ..., 13``.

    Parameters
    ----------
    onset : float, optional
        Etch time where the current starts.
    width : float, optional
        Etch time over which it rises.
    saturation_A : float, optional
        The current it saturates at (A).
    relative_spread : float, optional
        Half width of the band over the mean.
    times : array_like, optional
        Snapshot times.

    Returns
    -------
    ModelCurve
        The made-up curve.

    Raises
    ------
    ParameterError
        For a non-positive width or bad times.

    See Also
    --------
    synthetic_curve : A lab curve from it.

    Examples
    --------
    >>> from condperc import labdata
    >>> model = labdata.demo_model()
    >>> float(model.mean_A[3]), float(model.mean_A[-1]) < 1e-3
    (0.0, True)
    """
    t = np.arange(1.0, 14.0) if times is None else np.asarray(times, dtype=float)
    x = np.maximum(t - onset, 0.0) / width
    mean = saturation_A * x**2 / (1.0 + x**2)
    return ModelCurve.from_summary({"t": t, "current_mean_A": mean,
                                    "current_std_A": relative_spread * mean},
                                   source="demo model (made up, not from the mechanics)")


def synthetic_curve(model: ModelCurve, *, time_scale_s: float, time_offset_s: float = 0.0,
                    current_scale: float = 1.0, times_s, noise_A: float, rng=None,
                    outlier_fraction: float = 0.0, outlier_A: float = 0.0) -> LabCurve:
    """A SYNTHETIC lab curve: a · Ī((τ_lab − t0) / τ) plus Gaussian noise.

    Parameters
    ----------
    model : ModelCurve
    time_scale_s, time_offset_s, current_scale : float
        The true τ (s per etch-time unit), t0 (s) and a.
    times_s : array_like
        Sample times (s), increasing.
    noise_A : float
        Standard deviation of the white Gaussian noise (A).
    rng : int or numpy.random.Generator, optional
    outlier_fraction, outlier_A : float
        A fraction of the points, chosen at random, gets ``outlier_A`` added
        (spikes of a source meter changing range, say).

    Returns
    -------
    LabCurve
        With :data:`SYNTHETIC_NOTE` and the true values in its comments.

    Raises
    ------
    ParameterError
        For bad scales, times or noise.

    See Also
    --------
    demo_model : A model curve to start from.
    write_curve : Writes it to a file.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc import labdata
    >>> model = labdata.demo_model()
    >>> curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
    ...                                 noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    >>> curve.comments[0].startswith("SYNTHETIC")
    True
    """
    rng = np.random.default_rng(rng)
    if not (np.isfinite(noise_A) and noise_A >= 0):
        raise ParameterError(f"noise_A: must be a non-negative number, got {noise_A!r}")
    if not 0 <= outlier_fraction <= 1:
        raise ParameterError(f"outlier_fraction: must lie in [0, 1], got {outlier_fraction!r}")
    scaled = ScaledModel(model, time_scale_s, time_offset_s, current_scale)
    t = np.asarray(times_s, dtype=float)
    i = scaled.current(t) + noise_A * rng.standard_normal(t.size)
    if outlier_fraction > 0:
        hit = rng.random(t.size) < outlier_fraction
        i = i + np.where(hit, outlier_A, 0.0)
    comments = (SYNTHETIC_NOTE,
                f"true values: time_scale_s = {time_scale_s!r}, time_offset_s = "
                f"{time_offset_s!r}, current_scale = {current_scale!r}, noise_A = {noise_A!r}",
                f"model: {model.source}")
    return LabCurve(t, i, None, ("time (s)", "current (A)"), ("s", "A"), 0, comments)


def write_curve(curve: LabCurve, path: str | os.PathLike, *, time_unit: str = "s",
                current_unit: str = "A", delimiter: str = ",", time_name: str = "time",
                current_name: str = "current") -> Path:
    """Write a curve as a text table that :func:`read_curve` reads back.

    The curve's comments become ``#`` lines (so a synthetic curve says so
    in the file), then the header ``time (unit), current (unit)``, then one
    row per point with 12 significant digits.  Written to a temporary file
    and renamed into place.

    Parameters
    ----------
    curve : LabCurve
        The curve.
    path : str or os.PathLike
        The file.
    time_unit, current_unit : str, optional
        Units of the columns written.
    delimiter : str, optional
        Column separator.
    time_name, current_name : str, optional
        Column names.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OutputFileError
        If the file cannot be written.
    ParameterError
        For an unknown unit.

    See Also
    --------
    read_curve : Reads it back.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc import labdata
    >>> model = labdata.demo_model()
    >>> curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
    ...                                 noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    >>> import pathlib, tempfile
    >>> path = labdata.write_curve(curve, pathlib.Path(tempfile.mkdtemp()) / "c.csv",
    ...                            time_unit="min", current_unit="mA")
    >>> back = labdata.read_curve(path)
    >>> np.allclose(back.current_A, curve.current_A, rtol=1e-10)
    True
    """
    if delimiter not in (",", "\t", ";", " "):
        raise ParameterError(f"delimiter: must be ',', tab, ';' or ' ', got {delimiter!r}")
    path = Path(path)
    ft = _factor(time_unit, "s", f"{time_name} ({time_unit})", str(path))
    fi = _factor(current_unit, "A", f"{current_name} ({current_unit})", str(path))
    sep = "   " if delimiter == " " else delimiter  # wide spaces keep "name (unit)" apart
    lines = [f"# {c}" for c in curve.comments]
    lines.append(f"{time_name} ({time_unit}){sep}{current_name} ({current_unit})")
    lines += [f"{t / ft:.12g}{sep}{i / fi:.12g}" for t, i in zip(curve.time_s, curve.current_A,
                                                                  strict=True)]
    try:
        atomic_write(path, "\n".join(lines) + "\n")
    except OSError as exc:
        raise InputFileError(f"{path}: cannot write ({exc.strerror or exc})") from None
    return path
