"""Figures of a lab comparison: the lab I-t curve over the scaled model, and the residuals.

They are drawn in the lab file's own units (e.g. min and µA); a conductance
fit (``quantity="conductance"``) is drawn as G = I/V in siemens.
"""

from __future__ import annotations

import numpy as np

from ._style import OKABE_ITO, new_axes, plain, si_axis, si_log_axis, style

__all__ = ["plot_lab_fit", "plot_lab_residuals"]


def _pretty(unit: str) -> str:
    """``uA`` -> ``µA`` for the axis labels."""
    return "µ" + unit[1:] if unit.startswith("u") and len(unit) > 1 else unit


def _axes_units(fit):
    """Time factor and unit; the y factor, unit and name: the lab's current, or G in S.

    The y values are divided by the factor.  A conductance fit compares
    I_lab · V_model / V_lab with the model's current, so dividing by the
    model's bias gives the conductances themselves.
    """
    c = fit.curve
    if fit.quantity == "conductance" and fit.model_bias_V:
        return c.time_factor(), _pretty(c.units[0]), fit.model_bias_V, "S", "conductance G"
    return (c.time_factor(), _pretty(c.units[0]), c.current_factor(), _pretty(c.units[1]),
            "current")


def default_title(fit) -> str:
    """The lab file's name (flagged when it holds synthetic data) and fitted or predicted."""
    c = fit.curve
    name = plain(c.source.name) if c.source is not None else "lab curve"
    what = "fitted" if fit.fitted else "predicted from the etch rate"
    head = (f"SYNTHETIC data (from the model, not measured):\n{name}"
            if c.is_synthetic else f"{name}")
    return f"{head}, model {what}"


def _model_grid(fit, n: int = 600) -> np.ndarray:
    t = fit.curve.time_s
    lo, hi = fit.scaled.time_range_s
    return np.linspace(min(t[0], max(lo, t[0] - 0.1 * (t[-1] - t[0]))),
                       max(t[-1], min(hi, t[-1] + 0.1 * (t[-1] - t[0]))), n)


def fit_label(fit) -> str:
    """τ, t0, a with their errors, and R²."""
    def pm(v, e, unit=""):
        return f"{v:.4g} ± {e:.2g}{unit}" if np.isfinite(e) else f"{v:.4g}{unit}"

    return (f"τ = {pm(fit.time_scale_s, fit.time_scale_s_err, ' s')}, "
            f"t0 = {pm(fit.time_offset_s, fit.time_offset_s_err, ' s')},\n"
            f"a = {pm(fit.current_scale, fit.current_scale_err)}, R² = {fit.r_squared:.4f}")


def _outside_legend(ax, below: float = 0.2) -> None:
    """A legend under the axes (and their x label), off the data."""
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -below), ncols=2, handlelength=1.5)


def plot_lab_fit(fit, *, ax=None, log: bool = False, title: str | None = None, **style_kw):
    """The lab I-t curve over the scaled model: mean current, spread band, onsets.

    Parameters
    ----------
    fit : LabFit
        From :func:`condperc.labdata.fit`, ``predict`` + ``compare``.
    ax : matplotlib Axes, optional
    log : bool
        Logarithmic current axis, which shows the baseline before the onset
        (e.g. a 1e-11 A leakage); values <= 0 are not drawn there.
    title : str, optional
        Default: the lab file's name and whether the model was fitted.
    **style_kw
        Passed to the lab curve's ``plot``.

    Returns
    -------
    matplotlib.axes.Axes

    Notes
    -----
    Lab intervals outside the model band are shaded.  The legend sits below
    the axes, off the data.

    Raises
    ------
    AttributeError
        If ``fit`` is not a LabFit.

    See Also
    --------
    plot_lab_residuals : The residuals of the same fit.
    condperc.labdata.fit : Makes the fit.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc import labdata, plotting
    >>> model = labdata.demo_model()
    >>> curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
    ...                                 noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    >>> result = labdata.fit(curve, model)
    >>> plotting.plot_lab_fit(result).get_xlabel()  # doctest: +ELLIPSIS
    '...'
    """
    ft, tu, fi, iu, what = _axes_units(fit)
    c = fit.curve
    grid = _model_grid(fit)
    lo, hi = fit.scaled.band(grid)
    mean = fit.scaled.current(grid)
    lab = c.current_A
    with style():
        ax = new_axes(ax, aspect=0.7)
        floor = None
        if log:
            pos = np.concatenate([lab[lab > 0], mean[mean > 0]])
            floor = float(np.min(pos)) / 2 if pos.size else 1e-12

        def shown(y):
            y = np.asarray(y, dtype=float) / fi
            return np.where(y > 0, y, np.nan) if log else y

        band_lo = np.maximum(lo, floor) if log else lo
        ax.fill_between(grid / ft, band_lo / fi, np.maximum(hi, band_lo) / fi,
                        color=OKABE_ITO["sky"], alpha=0.4, lw=0, label=f"model band ({plain(fit.band)})")
        kw = dict(ls="none", marker=".", ms=2.5, color="k", alpha=0.75,
                  label=f"lab curve ({c.n_points} points)")
        kw.update(style_kw)
        ax.plot(c.time_s / ft, shown(lab), **kw)
        ax.plot(grid / ft, shown(mean), "-", color=OKABE_ITO["blue"], lw=1.6,
                label=("fitted" if fit.fitted else "predicted") + " model mean:\n" + fit_label(fit))
        for k, (a, b) in enumerate(fit.outside_band):
            ax.axvspan(a / ft, b / ft, color=OKABE_ITO["vermillion"], alpha=0.12, lw=0,
                       label="lab outside the band" if k == 0 else None)
        if np.isfinite(fit.lab_onset_s):
            ax.axvline(fit.lab_onset_s / ft, color="0.35", ls=":", lw=1,
                       label=f"lab onset {fit.lab_onset_s / ft:.4g} {tu}")
        ax.set_xlabel(f"time ({tu})")
        if log:
            ax.set_yscale("log")
            top = max(float(np.nanmax(lab)), float(np.max(hi))) / fi
            ax.set_ylim(floor / fi, top * 2)
            if iu in ("A", "S"):
                si_log_axis(ax.yaxis, iu)
            ax.set_ylabel(what if iu in ("A", "S") else f"{what} ({iu})")
        else:
            unit = si_axis(ax.yaxis, iu, hi / fi) if iu in ("A", "S") else iu
            ax.set_ylabel(f"{what} ({unit})")
        _outside_legend(ax)
        ax.set_title(title if title is not None else default_title(fit))
    return ax


def plot_lab_residuals(fit, *, ax=None, title: str | None = None, **style_kw):
    """Residuals I_lab − I_model against time, with the band and the noise tolerance.

    Returns
    -------
    matplotlib.axes.Axes

    Parameters
    ----------
    fit : LabFit
        A lab fit.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new figure).
    title : str, optional
        Axes title.
    **style_kw
        Passed to the residuals' markers.

    Raises
    ------
    AttributeError
        If ``fit`` is not a LabFit.

    See Also
    --------
    plot_lab_fit : The fit itself.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc import labdata, plotting
    >>> model = labdata.demo_model()
    >>> curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
    ...                                 noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    >>> result = labdata.fit(curve, model)
    >>> plotting.plot_lab_residuals(result).get_xlabel()  # doctest: +ELLIPSIS
    '...'
    """
    ft, tu, fi, iu, _what = _axes_units(fit)
    c = fit.curve
    pred = fit.scaled.current(c.time_s)
    lo, hi = fit.scaled.band(c.time_s)
    with style():
        ax = new_axes(ax, aspect=0.55)
        ax.fill_between(c.time_s / ft, (lo - pred) / fi, (hi - pred) / fi,
                        color=OKABE_ITO["sky"], alpha=0.4, lw=0,
                        label=f"model band ({plain(fit.band)}) − mean")
        ax.axhline(0.0, color=OKABE_ITO["blue"], lw=1)
        for s in (-fit.noise_k, fit.noise_k):
            ax.axhline(s * fit.noise_A / fi, color="0.4", ls="--", lw=0.8,
                       label=f"± {fit.noise_k:g} × lab noise (band tolerance)" if s > 0 else None)
        kw = dict(ls="none", marker=".", ms=2.5, color="k", label="lab − model")
        kw.update(style_kw)
        ax.plot(c.time_s / ft, fit.residuals_A / fi, **kw)
        for a, b in fit.outside_band:
            ax.axvspan(a / ft, b / ft, color=OKABE_ITO["vermillion"], alpha=0.12, lw=0)
        ax.set_xlabel(f"time ({tu})")
        unit = si_axis(ax.yaxis, iu, fit.residuals_A / fi) if iu in ("A", "S") else iu
        ax.set_ylabel(f"lab − model ({unit})")
        _outside_legend(ax, 0.32)
        ax.set_title(title if title is not None else
                     default_title(fit).rsplit(", model", 1)[0] + ": residuals")
    return ax
