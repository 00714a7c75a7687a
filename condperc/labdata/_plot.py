"""Figures of a lab comparison: the overlay (linear and log current) and the residuals.

They are drawn by :func:`condperc.plotting.plot_lab_fit` and
:func:`condperc.plotting.plot_lab_residuals`, on the lab file's own units.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..plotting import plot_lab_fit, plot_lab_residuals, save_figure
from ..plotting._style import new_figure, style
from ._fit import LabFit

__all__ = ["plot_overlay", "plot_residuals", "save_figures"]


def plot_overlay(fit: LabFit, *, title: str | None = None, log: bool | None = None):
    """The lab curve over the scaled model, as a :class:`matplotlib.figure.Figure`.

    Parameters
    ----------
    fit : LabFit
    title : str, optional
        Title of the (first) panel; default names the lab file.
    log : bool, optional
        One panel with a linear (False) or log (True) current axis; default
        (None) both side by side, so the baseline before the onset shows.

    Returns
    -------
    matplotlib.figure.Figure
        One panel.

    Raises
    ------
    AttributeError
        If ``fit`` is not a LabFit.

    See Also
    --------
    plot_residuals : The residuals.
    condperc.plotting.plot_lab_fit : The same drawn into given axes.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc import labdata
    >>> model = labdata.demo_model()
    >>> curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
    ...                                 noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    >>> result = labdata.fit(curve, model)
    >>> type(labdata.plot_overlay(result)).__name__
    'Figure'
    """

    with style():
        fig = new_figure(2.0 if log is None else 1.0, 0.85)
        axes = fig.subplots(1, 2) if log is None else [fig.add_subplot()]
    if log is None:
        plot_lab_fit(fit, ax=axes[0], title=title)
        what = "conductance" if fit.quantity == "conductance" else "current"
        plot_lab_fit(fit, ax=axes[1], log=True, title=f"log {what}: the baseline and the rise")
        axes[1].get_legend().remove()
    else:
        plot_lab_fit(fit, ax=axes[0], log=log, title=title)
    return fig


def plot_residuals(fit: LabFit, *, title: str | None = None):
    """Residuals I_lab − I_model, as a :class:`matplotlib.figure.Figure`.

    Parameters
    ----------
    fit : LabFit
        A lab fit.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.figure.Figure
        One panel.

    Raises
    ------
    AttributeError
        If ``fit`` is not a LabFit.

    See Also
    --------
    plot_overlay : The curves themselves.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc import labdata
    >>> model = labdata.demo_model()
    >>> curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
    ...                                 noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    >>> result = labdata.fit(curve, model)
    >>> type(labdata.plot_residuals(result)).__name__
    'Figure'
    """

    return plot_lab_residuals(fit, title=title).figure


def _caption(fit: LabFit, what: str) -> str:
    c = fit.curve
    name = c.source.name if c.source is not None else "a lab curve"
    synthetic = " (SYNTHETIC data, not a measurement)" if c.is_synthetic else ""
    how = "fitted" if fit.fitted else "predicted from the etch rate"
    return (f"{what} {name}{synthetic}: model {how}, R² = {fit.r_squared:.4f}, "
            f"{len(fit.outside_band)} intervals outside the model band.")


def save_figures(fit: LabFit, folder: str | os.PathLike, *, title: str | None = None,
                 dpi: int = 200) -> dict[str, Path]:
    """Write ``overlay.png`` and ``residuals.png`` (each with a PDF beside it) into ``folder``.

    Each file is written to a temporary name in ``folder`` and renamed into
    place, with a one-line caption in its metadata.  Returns the paths by
    name.

    Parameters
    ----------
    fit : LabFit
        A lab fit.
    folder : str or os.PathLike
        Where to write (created if missing).
    title : str, optional
        Axes title.
    dpi : int, optional
        Resolution of the PNGs.

    Returns
    -------
    dict of str to Path
        The files written, by name.

    Raises
    ------
    OutputFileError
        If a file cannot be written.

    See Also
    --------
    plot_overlay, plot_residuals : The figures.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc import labdata
    >>> model = labdata.demo_model()
    >>> curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
    ...                                 noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    >>> result = labdata.fit(curve, model)
    >>> import tempfile
    >>> sorted(labdata.save_figures(result, tempfile.mkdtemp()))
    ['overlay.pdf', 'overlay.png', 'residuals.pdf', 'residuals.png']
    """

    curve = "G-t curve (G = I/V)" if fit.quantity == "conductance" else "I-t curve"
    figs = {"overlay.png": (plot_overlay(fit, title=title),
                            _caption(fit, f"Lab {curve} over the scaled model:")),
            "residuals.png": (plot_residuals(fit, title=title),
                              _caption(fit, "Residuals lab - model of"))}  # both drawn first
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for name, (fig, caption) in figs.items():
        for fmt, path in save_figure(fig, folder / name, caption=caption, dpi=dpi).items():
            out[name if fmt == "png" else path.name] = path
    return out
