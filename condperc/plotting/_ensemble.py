"""Ensemble figures: G(t), P_span(t), cluster sizes, finite-size scaling."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import CondpercError, IllPosedFitError
from .._params import _ADDED_FIELDS, params_from_dict
from ..scaling import fit_onset
from ._data import as_result
from ._style import (
    OKABE_ITO,
    SEQUENTIAL,
    new_axes,
    note,
    paper_window,
    si_axis,
    si_format,
    si_log_axis,
    style,
    time_label,
)

__all__ = ["onset_fit_problem", "plot_cluster_sizes", "plot_conductance", "plot_fss",
           "plot_spanning"]

#: Last etch time of the paper's study.
PAPER_T_MAX = 13.0


@dataclass(frozen=True)
class _Ensemble:
    """Per-run arrays of an experiment, whatever it came as."""

    t: np.ndarray
    conductance: np.ndarray  # (runs, t), S
    spans: np.ndarray        # (runs, t), 0/1
    params: Any
    dataset: Any

    @property
    def runs(self) -> int:
        return int(self.conductance.shape[0])

    def describe(self) -> str:
        """``"20 runs, 12 × 12, free boundary"``."""
        p = self.params
        runs = f"{self.runs} run{'s' if self.runs != 1 else ''}"
        if p is None:
            return runs
        return f"{runs}, {p.rows} × {p.cols}, {p.boundary} boundary"


def _ensemble(data) -> _Ensemble:
    """An ExperimentResult, its folder or its xarray Dataset as per-run arrays."""
    ds = data if _is_dataset(data) else as_result(data).dataset
    params = None if _is_dataset(data) else as_result(data).params
    if params is None:
        params = _params_from_attrs(ds.attrs)
    missing = [v for v in ("conductance_S", "spans") if v not in ds]
    if missing:
        raise CondpercError(f"data: the dataset has no {', '.join(missing)} variable")
    return _Ensemble(np.asarray(ds["t"].values, dtype=float),
                     np.asarray(ds["conductance_S"].values, dtype=float),
                     np.asarray(ds["spans"].values, dtype=float), params, ds)


def _is_dataset(obj) -> bool:
    return type(obj).__name__ == "Dataset" and hasattr(obj, "data_vars")


def _params_from_attrs(attrs):
    keys = {k[len("param_"):]: v for k, v in attrs.items() if k.startswith("param_")}
    if not keys:
        return None

    try:
        # a dataset written before a field existed means its old behaviour
        return params_from_dict({**_ADDED_FIELDS, **keys})
    except CondpercError:
        return None


def _result_input(data):
    """(summary, dataset, params) from a result, a folder."""
    if isinstance(data, (str, os.PathLike)) or hasattr(data, "summary"):
        res = as_result(data)
        return res.summary, res.dataset, res.params
    raise CondpercError(f"data: expected an ExperimentResult or its folder, got "
                        f"{type(data).__name__}")


# -- G(t) ---------------------------------------------------------------------

def plot_conductance(data, *, ax=None, log: bool = False, current: bool = True,
                     show_runs: int = 200, legend: bool = True, **style_kw):
    """The array's conductance G(t) across an ensemble of etch runs.

    Draws each run faintly (up to ``show_runs`` of them), the 10-90 % band of
    the runs, their median (dashed) and their mean (solid, with markers).

    Parameters
    ----------
    data : ExperimentResult, path or xarray.Dataset
        An experiment, its output folder, or its ``dataset``.
    ax : matplotlib Axes, optional
        Where to draw; a new 8.5 cm wide figure is made if omitted.
    log : bool
        Logarithmic G axis.  Runs and statistics that are 0 (no path
        between the electrodes) are not drawn there; the band is clipped at
        the axis floor.
    current : bool
        Add a right-hand axis with the current I = V G at the bias voltage.
    show_runs : int
        Most single runs to draw.
    legend : bool
        Put a legend below the axes.
    **style_kw
        Passed to the mean curve's ``plot`` (e.g. ``color``, ``label``).

    Returns
    -------
    matplotlib.axes.Axes

    Notes
    -----
    Axis ticks carry SI prefixes (µS, mS).  The title names the ensemble
    and the bias; a dotted line marks the end of the paper's window
    (t = 13) when the etch goes beyond it.  When no run conducts at any
    time, the figure says so instead of drawing a flat line.

    Raises
    ------
    CondpercError
        If ``data`` is not a result, a run or the folder of one.

    See Also
    --------
    plot_spanning : P_span(t) of the same ensemble.
    condperc.circuit.conductance_history : G(t) of one run.

    Examples
    --------
    >>> import condperc as cp
    >>> from condperc import plotting
    >>> res = cp.run_experiment(cp.preset("paper", rows=4, cols=4, boundary="free", t_max=3),
    ...                         runs=2, rng=1)
    >>> plotting.plot_conductance(res, log=True).get_ylabel()
    'conductance G'
    """
    from matplotlib.collections import (
        LineCollection,  # lazy: matplotlib loads with the first figure
    )

    e = _ensemble(data)
    t, g = e.t, e.conductance
    with style():
        ax = new_axes(ax)
        conducts = bool(np.any(g > 0))
        mean = g.mean(axis=0)
        median = np.median(g, axis=0)
        lo, hi = np.percentile(g, [10, 90], axis=0)
        positive = np.concatenate([g[g > 0], mean[mean > 0]])
        floor = float(positive.min()) / 2 if positive.size else 1e-9
        shown = g[: max(0, int(show_runs))]

        def masked(y):
            y = np.asarray(y, dtype=float)
            return np.where(y > 0, y, np.nan) if log else y

        if len(shown):
            segs = [np.column_stack((t, masked(y))) for y in shown]
            ax.add_collection(LineCollection(
                segs, colors="0.55", linewidths=0.5, alpha=min(0.6, 6.0 / len(shown) + 0.1),
                label=f"single runs ({len(shown)})", zorder=1))
        band_lo = np.maximum(lo, floor) if log else lo
        ax.fill_between(t, band_lo, np.where(hi > 0, hi, band_lo) if log else hi,
                        color=OKABE_ITO["sky"], alpha=0.35, lw=0, label="10–90 % of runs",
                        zorder=2)
        ax.plot(t, masked(median), "--", color=OKABE_ITO["orange"], lw=1.2, label="median",
                zorder=3)
        kw = dict(color=OKABE_ITO["blue"], marker="o", ms=2.5, lw=1.4, label="mean")
        kw.update(style_kw)
        ax.plot(t, masked(mean), zorder=4, **kw)
        ax.set_xlim(t.min(), t.max())
        ax.set_xlabel(time_label(e.params))
        if log:
            ax.set_yscale("log")
            if conducts:
                ax.set_ylim(floor, float(positive.max()) * 2)
            else:
                ax.set_ylim(1e-6, 1e-2)
            si_log_axis(ax.yaxis, "S")
            ax.set_ylabel("conductance G")
        else:
            if conducts:
                unit = si_axis(ax.yaxis, "S", hi if hi.max() > 0 else g)
                ax.set_ylim(0, max(float(hi.max()), float(mean.max())) * 1.08)
            else:
                unit = "S"
                ax.set_ylim(-0.05, 1)
                ax.set_yticks([0])
            ax.set_ylabel(f"conductance G ({unit})")
        paper_window(ax, t, PAPER_T_MAX)
        bias = getattr(e.params, "bias_voltage", None)
        where = f"bias {si_format(bias, 'V')}" if bias else ""
        ax.set_title(f"G(t): {e.describe()}" + (f", {where}" if where else ""))
        if current and bias:
            sec = ax.secondary_yaxis("right", functions=(lambda x: x * bias,
                                                         lambda x: x / bias))
            if log:
                si_log_axis(sec.yaxis, "A", np.array(ax.get_ylim()) * bias)
                sec.set_ylabel("current I = V G")
            else:
                top = ax.get_ylim()[1] * bias
                unit = si_axis(sec.yaxis, "A", [top if conducts else 0.0])
                sec.set_ylabel(f"current I = V G ({unit})")
                if not conducts:
                    sec.set_yticks([0])
        if conducts and legend:
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), ncols=2)
        elif not conducts:
            note(ax, f"no run conducts by t = {t.max():g}:\n"
                     f"G = 0 in all {e.runs} runs (no spanning cluster)")
    return ax


# -- P_span(t) ----------------------------------------------------------------

def onset_fit_problem(fit, t, P) -> str | None:
    """Why an onset fit of P_span(t) is not worth drawing, or None if it is.

    A fit is shown only when its onset is located by the data: finite,
    non-zero errors, a t_c strictly between the last zero sample and the
    first positive one (a t_c on a sample or on a bound of the fit means the
    data do not fix it), and an exponent away from the fit's bounds.

    Parameters
    ----------
    fit : OnsetFit or None
        The fit, or None when it failed.
    t, P : array_like
        The etch times and P_span it was fitted to.

    Returns
    -------
    str or None
        The reason in words, or None for a fit worth drawing.

    Raises
    ------
    TypeError
        If ``t`` or ``P`` is not numeric.

    See Also
    --------
    plot_spanning : Draws the fit only when this is None.

    Examples
    --------
    >>> from condperc import plotting
    >>> plotting.onset_fit_problem(None, [1.0, 2.0, 3.0], [0.0, 0.0, 0.0])  # doctest: +ELLIPSIS
    '...'
    """
    if fit is None:
        return "no fit"
    t = np.asarray(t, dtype=float)
    P = np.asarray(P, dtype=float)
    pos = np.flatnonzero(P > 0)
    if pos.size == 0 or pos[0] == 0:
        return "no onset within the etch"
    last_zero, first_pos = t[pos[0] - 1], t[pos[0]]
    step = float(np.min(np.diff(t))) if t.size > 1 else 1.0
    tol = 1e-3 * step
    if not (np.isfinite(fit.t_c_err) and fit.t_c_err > 0):
        return "no error estimate for t_c"
    if not (np.isfinite(fit.exponent_err) and fit.exponent_err > 0):
        return "no error estimate for x"
    if abs(fit.t_c - last_zero) < tol:
        return f"t_c on the last zero sample (t = {last_zero:g})"
    # the fit bounds t_c to (last zero - one step, first positive sample)
    if fit.t_c <= last_zero - step + tol or fit.t_c >= first_pos - tol:
        return f"t_c = {fit.t_c:.3g} on a bound of the fit"
    if fit.t_c_err > step:
        return f"t_c uncertain by ± {fit.t_c_err:.2g} (> one step)"
    if fit.exponent <= 1e-5 or fit.exponent >= 99.0:
        return "x on a bound of the fit"
    return None


def _fit_onset(t, P, runs):
    sigma = np.sqrt(np.maximum(P * (1 - P), 1.0 / runs) / runs)
    try:
        return fit_onset(t, P, sigma=sigma, absolute_sigma=True)
    except (IllPosedFitError, CondpercError):
        return None


def plot_spanning(data, *, ax=None, fit="auto", **style_kw):
    """The probability P_span(t) that a cluster joins the two electrodes' columns.

    Parameters
    ----------
    data : ExperimentResult or path
        An experiment or its output folder.
    ax : matplotlib Axes, optional
    fit : "auto", OnsetFit or None
        The onset fit ``P = a (t - t_c)^x`` to draw: ``"auto"`` fits it here
        (binomial errors), None draws none.  A fit is drawn only when
        :func:`onset_fit_problem` finds nothing wrong with it; otherwise
        the figure says why it is left out.
    **style_kw
        Passed to the P_span curve's ``plot``.

    Returns
    -------
    matplotlib.axes.Axes

    Notes
    -----
    The band is the 95 % Wilson score interval of the binomial proportion.

    Raises
    ------
    CondpercError
        If ``data`` is not a result, a run or the folder of one.

    See Also
    --------
    onset_fit_problem : When the fit is left out.
    condperc.scaling.fit_onset : The fit.

    Examples
    --------
    >>> import condperc as cp
    >>> from condperc import plotting
    >>> res = cp.run_experiment(cp.preset("paper", rows=4, cols=4, boundary="free", t_max=3),
    ...                         runs=2, rng=1)
    >>> plotting.plot_spanning(res).get_xlabel()
    'etch time t (unit: v₀ = 50 nm of exposed length)'
    """
    summary, _, params = _result_input(data)
    t = summary["t"].to_numpy(dtype=float)
    P = summary["p_span"].to_numpy(dtype=float)
    runs = int(summary["runs"].iloc[0])
    with style():
        ax = new_axes(ax)
        ax.fill_between(t, summary["p_span_low"], summary["p_span_high"], lw=0,
                        color=OKABE_ITO["sky"], alpha=0.35, label="95 % Wilson interval")
        kw = dict(color=OKABE_ITO["blue"], marker="o", ms=3, label="P_span")
        kw.update(style_kw)
        ax.plot(t, P, **kw)
        if isinstance(fit, str) and fit == "auto":
            fit = _fit_onset(t, P, runs)
        problem = onset_fit_problem(fit, t, P) if fit is not None else None
        if fit is not None and problem is None:
            tt = np.linspace(max(fit.t_c, t.min()), t.max(), 300)
            ax.plot(tt, fit(tt), "--", color=OKABE_ITO["vermillion"], lw=1.2,
                    label=(f"a (t − t_c)^x: t_c = {fit.t_c:.2f} ± {fit.t_c_err:.2f},\n"
                           f"x = {fit.exponent:.2f} ± {fit.exponent_err:.2f}"))
        elif fit is not None:
            ax.plot([], [], ls="none", label=f"onset fit not shown:\n{problem}")
        ax.set_xlim(t.min(), t.max())
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel(time_label(params))
        ax.set_ylabel("spanning probability P_span")
        paper_window(ax, t, PAPER_T_MAX)
        desc = f"{runs} runs" + (f", {params.rows} × {params.cols}, {params.boundary} boundary"
                                 if params is not None else "")
        ax.set_title(f"P_span(t): {desc}")
        ax.legend(loc="upper left")
        if not np.any(P > 0):
            high = float(np.asarray(summary["p_span_high"])[-1])
            note(ax, f"no run spans by t = {t.max():g}\n(0 of {runs}; "
                     f"P_span < {high:.2g} at 95 %)")
    return ax


# -- cluster sizes ------------------------------------------------------------

def plot_cluster_sizes(data, *, ax=None, **style_kw):
    """How bundling proceeds: the fraction of wires in clusters of each size over time.

    Ensemble means of ``size_fraction``, stacked by log2 size bin: single
    wires, pairs and triples (2-3), 2 x 2 bundles (4-7), bundles of bundles.

    Parameters
    ----------
    data : ExperimentResult, path or xarray.Dataset
    ax : matplotlib Axes, optional
    **style_kw
        Passed to ``stackplot``.

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    CondpercError
        If ``data`` is not a result, a run or the folder of one.

    See Also
    --------
    plot_snapshots : The clusters themselves.

    Examples
    --------
    >>> import condperc as cp
    >>> from condperc import plotting
    >>> res = cp.run_experiment(cp.preset("paper", rows=4, cols=4, boundary="free", t_max=3),
    ...                         runs=2, rng=1)
    >>> plotting.plot_cluster_sizes(res).get_xlabel()
    'etch time t (unit: v₀ = 50 nm of exposed length)'
    """
    import matplotlib  # lazy: matplotlib loads with the first figure

    e = _ensemble(data)
    if "size_fraction" not in e.dataset:
        raise CondpercError("data: the dataset has no size_fraction variable")
    frac = np.asarray(e.dataset["size_fraction"].values, dtype=float).mean(axis=0)
    t = e.t
    used = np.nonzero(frac.max(axis=0) > 0)[0]
    labels = [("1" if b == 0 else f"{2**b}–{2**(b + 1) - 1}") for b in used]
    cmap = matplotlib.colormaps[SEQUENTIAL]
    colors = [cmap(i / max(len(used) - 1, 1)) for i in range(len(used))]
    with style():
        ax = new_axes(ax, width=1.15)
        kw = dict(labels=labels, colors=colors, edgecolor="white", lw=0.3)
        kw.update(style_kw)
        ax.stackplot(t, frac[:, used].T, **kw)
        ax.set_xlim(t.min(), t.max())
        ax.set_ylim(0, 1)
        ax.set_xlabel(time_label(e.params))
        ax.set_ylabel("fraction of wires")
        ax.set_title(f"cluster sizes: mean of {e.describe()}")
        paper_window(ax, t, PAPER_T_MAX)
        ax.legend(title="wires per\ncluster", loc="center left", bbox_to_anchor=(1.01, 0.5),
                  reverse=True)
    return ax


# -- finite-size scaling ------------------------------------------------------

def _sizes(data) -> dict[int, Any]:
    """{L: ExperimentResult} from a dict of results or folders, or a study folder."""

    if isinstance(data, (str, os.PathLike)):
        folder = Path(data)
        found = {}
        for sub in sorted(folder.glob("size-*")):
            try:
                L = int(sub.name.split("-", 1)[1])
            except ValueError:
                continue
            found[L] = sub
        if not found:
            raise CondpercError(f"{folder}: no size-L folders of a paper study")
        data = found
    if not isinstance(data, dict) or not data:
        raise CondpercError("data: expected {L: ExperimentResult or folder} or a study folder")
    return {int(L): as_result(v) for L, v in sorted(data.items())}


def plot_fss(data, *, ax=None, collapse=None, **style_kw):
    """Finite-size scaling: P_span(t) for several array sizes L, or their collapse.

    Parameters
    ----------
    data : dict of int to ExperimentResult (or folder), or a path
        One ensemble per size, or the output folder of ``condperc paper``
        (its ``size-L`` folders).
    ax : matplotlib Axes, optional
    collapse : CollapseFit, optional
        With a data-collapse fit (:func:`condperc.scaling.fit_collapse`),
        draw P_span against the scaling variable ``(t - t_c) L^(1/ν)``
        instead of t.
    **style_kw
        Passed to each size's ``plot``.

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    CondpercError
        If ``data`` is not a mapping of sizes to results or folders.

    See Also
    --------
    condperc.scaling.fit_collapse : The collapse it can draw.

    Examples
    --------
    >>> import condperc as cp
    >>> from condperc import plotting
    >>> runs = {L: cp.run_experiment(cp.preset("paper", rows=L, cols=L, t_max=2), runs=2, rng=1)
    ...         for L in (3, 4)}
    >>> len(plotting.plot_fss(runs).get_lines())
    2
    """
    results = _sizes(data)
    colours = [OKABE_ITO[k] for k in ("blue", "orange", "green", "vermillion", "purple",
                                      "sky", "black")]
    markers = "osD^v<>"
    with style():
        ax = new_axes(ax)
        params = None
        for n, (L, res) in enumerate(results.items()):
            s = res.summary
            t = s["t"].to_numpy(dtype=float)
            x = t if collapse is None else collapse.scaled(t, L)
            c = colours[n % len(colours)]
            if collapse is None:
                ax.fill_between(x, s["p_span_low"], s["p_span_high"], color=c, alpha=0.12,
                                lw=0)
            kw = dict(color=c, marker=markers[n % len(markers)], ms=3,
                      ls="-" if collapse is None else "none", lw=1,
                      label=f"L = {L} ({int(s['runs'].iloc[0])} runs)")
            kw.update(style_kw)
            ax.plot(x, s["p_span"], **kw)
            params = res.params
        ax.set_ylim(-0.02, 1.02)
        ax.set_ylabel("spanning probability P_span")
        if collapse is None:
            ax.set_xlabel(time_label(params))
            bc = f", {params.boundary} boundary" if params is not None else ""
            ax.set_title(f"P_span(t) by array size L × L{bc}")
            paper_window(ax, np.concatenate([r.summary["t"].to_numpy() for r in
                                             results.values()]), PAPER_T_MAX)
        else:
            ax.set_xlabel("scaling variable (t − t_c) L^(1/ν)")
            ax.set_title(f"collapse: t_c = {collapse.p_c:.2f} ± {collapse.p_c_err:.2f}, "
                         f"ν = {collapse.nu:.2f} ± {collapse.nu_err:.2f}, "
                         f"χ²/dof = {collapse.chi2_per_dof:.1f}")
        ax.legend(loc="upper left")
    return ax
