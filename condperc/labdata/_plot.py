"""Figures of a lab comparison: the overlay and the residuals.

Both are drawn on :class:`matplotlib.figure.Figure` objects (no pyplot, no
global state), on the lab file's own units.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .._io import atomic_path as atomic_output
from ._fit import LabFit

__all__ = ["plot_overlay", "plot_residuals", "save_figures"]


def _figure(**kwargs):
    from matplotlib.figure import Figure

    return Figure(layout="constrained", **kwargs)


def _pretty(unit: str) -> str:
    """``uA`` -> ``µA`` for the axis labels."""
    return "µ" + unit[1:] if unit.startswith("u") and len(unit) > 1 else unit


def _axes_units(fit: LabFit):
    c = fit.curve
    return c.time_factor(), _pretty(c.units[0]), c.current_factor(), _pretty(c.units[1])


def _default_title(fit: LabFit) -> str:
    c = fit.curve
    name = c.source.name if c.source is not None else "lab curve"
    what = "fitted" if fit.fitted else "predicted from the etch rate"
    head = (f"SYNTHETIC data (made from the model, not a measurement): {name}"
            if c.is_synthetic else f"{name}")
    return f"{head}\nmodel {what}"


def _model_grid(fit: LabFit, n: int = 600) -> np.ndarray:
    t = fit.curve.time_s
    lo, hi = fit.scaled.time_range_s
    return np.linspace(min(t[0], max(lo, t[0] - 0.1 * (t[-1] - t[0]))),
                       max(t[-1], min(hi, t[-1] + 0.1 * (t[-1] - t[0]))), n)


def _label(fit: LabFit) -> str:
    def pm(v, e, unit=""):
        return f"{v:.4g} ± {e:.2g}{unit}" if np.isfinite(e) else f"{v:.4g}{unit}"

    return (f"τ = {pm(fit.time_scale_s, fit.time_scale_s_err, ' s')}, "
            f"t0 = {pm(fit.time_offset_s, fit.time_offset_s_err, ' s')}, "
            f"a = {pm(fit.current_scale, fit.current_scale_err)}, R² = {fit.r_squared:.4f}")


def plot_overlay(fit: LabFit, *, title: str | None = None):
    """The lab curve over the scaled model: mean current and spread band.

    Lab intervals outside the band are shaded.  Returns a
    :class:`matplotlib.figure.Figure`.
    """
    ft, tu, fi, iu = _axes_units(fit)
    fig = _figure(figsize=(7.5, 4.8))
    ax = fig.add_subplot()
    grid = _model_grid(fit)
    lo, hi = fit.scaled.band(grid)
    ax.fill_between(grid / ft, lo / fi, hi / fi, color="C1", alpha=0.25,
                    label=f"model band ({fit.band})")
    c = fit.curve
    ax.plot(c.time_s / ft, c.current_A / fi, ".", ms=3, color="k", alpha=0.7,
            label=f"lab curve ({c.n_points} points)")
    ax.plot(grid / ft, fit.scaled.current(grid) / fi, "-", color="C0", lw=2,
            label=("fitted" if fit.fitted else "predicted") + " model mean: " + _label(fit))
    for k, (a, b) in enumerate(fit.outside_band):
        ax.axvspan(a / ft, b / ft, color="C3", alpha=0.12, lw=0,
                   label="lab outside the band" if k == 0 else None)
    if np.isfinite(fit.lab_onset_s):
        ax.axvline(fit.lab_onset_s / ft, color="0.4", ls=":", lw=1,
                   label=f"lab onset {fit.lab_onset_s / ft:.4g} {tu}")
    ax.set_xlabel(f"time ({tu})")
    ax.set_ylabel(f"current ({iu})")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(title if title is not None else _default_title(fit), fontsize=9)
    return fig


def plot_residuals(fit: LabFit, *, title: str | None = None):
    """Residuals I_lab − I_model against time, with the band and the noise level."""
    ft, tu, fi, iu = _axes_units(fit)
    fig = _figure(figsize=(7.5, 3.6))
    ax = fig.add_subplot()
    c = fit.curve
    pred = fit.scaled.current(c.time_s)
    lo, hi = fit.scaled.band(c.time_s)
    ax.fill_between(c.time_s / ft, (lo - pred) / fi, (hi - pred) / fi, color="C1", alpha=0.25,
                    label=f"model band ({fit.band}) − mean")
    ax.axhline(0.0, color="C0", lw=1)
    for s in (-fit.noise_k, fit.noise_k):
        ax.axhline(s * fit.noise_A / fi, color="0.5", ls="--", lw=0.8,
                   label=f"± {fit.noise_k:g} × lab noise (band tolerance)" if s > 0 else None)
    ax.plot(c.time_s / ft, fit.residuals_A / fi, ".", ms=3, color="k")
    for a, b in fit.outside_band:
        ax.axvspan(a / ft, b / ft, color="C3", alpha=0.12, lw=0)
    ax.set_xlabel(f"time ({tu})")
    ax.set_ylabel(f"lab − model ({iu})")
    ax.legend(fontsize=7, loc="best")
    ax.set_title(title if title is not None else
                 _default_title(fit).splitlines()[0] + ": residuals", fontsize=9)
    return fig


def _save(fig, path: Path, dpi: int) -> None:
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip("."))


def save_figures(fit: LabFit, folder: str | os.PathLike, *, title: str | None = None,
                 dpi: int = 120) -> dict[str, Path]:
    """Write ``overlay.png`` and ``residuals.png`` into ``folder`` (created), atomically.

    Each file is written to a temporary name in ``folder`` and renamed into
    place.  Returns the paths by name.
    """
    figs = {"overlay.png": plot_overlay(fit, title=title),
            "residuals.png": plot_residuals(fit, title=title)}  # draw both before writing
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for name, fig in figs.items():
        _save(fig, folder / name, dpi)
        out[name] = folder / name
    return out
