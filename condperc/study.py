"""The source paper's numerical study, reproduced beside the exact answers.

:func:`run_paper_study` repeats what Silverberg (2008) did: ensembles of
etch runs at t = 1..13, the probability of a spanning cluster against etch
time fitted as P ∝ (t - t_c)^x (its Fig. 6), P and S against the contact
probability p with the fits that gave its β and γ (Figs. 7 and 8), and the
scaling relations of its Eq. 14.  It does so for the paper preset (the
constants as printed) and the gold preset (corrected constants), adds a
finite-size-scaling analysis over several array sizes, and writes a report
(Markdown and HTML) that sets the paper's numbers, condperc's fits by the
paper's method, condperc's finite-size-scaling estimates and the exact 2D
percolation values side by side.
"""

from __future__ import annotations

import fnmatch
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import scaling
from ._errors import CondpercError, IllPosedFitError, InputFileError, ParameterError
from ._io import TEMPORARY_GLOB, atomic_write_text, make_folder
from ._params import preset
from ._report import Report
from ._version import __version__
from .audit import EXACT_2D_EXPONENTS, PAPER_EXPONENTS, audit_table, paper_audit
from .experiment import run_experiment
from .mechanics import simulate_etch
from .plotting import plot_fss, plot_snapshots, plot_spanning, save_figure
from .plotting._figures import conductance_figure
from .plotting._style import OKABE_ITO, new_axes, new_figure, note, style, time_label

__all__ = ["PaperStudy", "run_paper_study"]

#: The paper's onset fit (its Fig. 6): t_c = 4, x = 2.8.
PAPER_ONSET = dict(t_c=4.0, exponent=2.8)


@dataclass(frozen=True)
class PresetAnalysis:
    """Fits of one preset's ensemble, the paper's way and the exact way."""

    name: str
    result: Any
    onset: Any = None
    beta_paper: Any = None      # P_span against p, as the paper fitted it
    beta_strength: Any = None   # the order parameter P_inf against p
    gamma: Any = None
    relations: Any = None
    problems: dict = field(default_factory=dict)


@dataclass(frozen=True)
class PaperStudy:
    """Everything :func:`run_paper_study` computed; the report is in ``out``.

    Attributes
    ----------
    out : Path
        The report folder (``report.md``, ``report.html``, ``report.json``,
        ``figures/`` and one experiment folder per ensemble).
    analyses : dict
        ``analyses[model][preset]``: the paper's fits on each ensemble.
    collapse : dict
        ``collapse[model]``: the finite-size-scaling collapse, or None.
    size_onsets : dict
        ``size_onsets[model]``: the onset fit of each array size.
    numbers : dict
        What ``report.json`` holds.

    See Also
    --------
    run_paper_study : Makes one.

    Examples
    --------
    A study of a few minutes on small arrays:

    >>> import tempfile
    >>> from condperc.study import run_paper_study
    >>> study = run_paper_study(runs=3, size=6, sizes=(5, 6), fss_runs=2,
    ...                         out=tempfile.mkdtemp())  # doctest: +SKIP
    >>> sorted(study.analyses)  # doctest: +SKIP
    ['sliding', 'welded']
    """

    out: Path
    analyses: dict
    collapse: Any
    size_onsets: dict
    numbers: dict

    def __repr__(self) -> str:
        """One line: the folder and the contact models studied."""
        return f"PaperStudy({', '.join(self.analyses)}, out={str(self.out)!r})"


def _binomial_sigma(p, n):
    p = np.asarray(p, dtype=float)
    return np.sqrt(np.maximum(p * (1 - p), 1.0 / n) / n)


def _fit(problems, key, func, *args, **kwargs):
    try:
        return func(*args, **kwargs)
    except IllPosedFitError as exc:
        problems[key] = str(exc)
        return None


def analyse(name: str, result) -> PresetAnalysis:
    """The paper's fits on one experiment's summary."""

    s = result.summary
    n = int(s["runs"].iloc[0])
    t = s["t"].to_numpy()
    P = s["p_span"].to_numpy()
    p = s["p_contact"].to_numpy()
    S = s["mean_size"].to_numpy()
    strength = s["strength"].to_numpy()
    problems: dict[str, str] = {}
    onset = _fit(problems, "onset", scaling.fit_onset, t, P, sigma=_binomial_sigma(P, n),
                 absolute_sigma=True)
    # P and p are both functions of t: take the points where p grows, so p is a valid abscissa
    keep = np.concatenate(([True], np.diff(p) > 0))
    beta_paper = _fit(problems, "beta_paper", scaling.fit_beta, p[keep], P[keep],
                      sigma=_binomial_sigma(P[keep], n), absolute_sigma=True)
    beta_strength = _fit(problems, "beta_strength", scaling.fit_beta, p[keep], strength[keep])
    gamma = _fit(problems, "gamma", scaling.fit_gamma, p[keep], S[keep])
    relations = None
    if beta_paper is not None and gamma is not None:
        relations = scaling.scaling_relations(beta_paper.exponent, gamma.exponent,
                                              beta_err=beta_paper.exponent_err,
                                              gamma_err=gamma.exponent_err)
    return PresetAnalysis(name, result, onset, beta_paper, beta_strength, gamma, relations,
                          problems)


def _check_study_args(runs, sizes, fss_runs, n_bootstrap):
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 2:
        raise ParameterError(f"runs: must be an integer >= 2, got {runs!r}")
    sizes = tuple(sizes)
    if any(isinstance(L, bool) or not isinstance(L, int) or L < 3 for L in sizes):
        raise ParameterError(f"sizes: array sizes must be integers >= 3, got {sizes!r}")
    if len(set(sizes)) != len(sizes):
        raise ParameterError(f"sizes: each size once, got {sizes!r}")
    if fss_runs is not None and (not isinstance(fss_runs, int) or fss_runs < 2):
        raise ParameterError(f"fss_runs: must be an integer >= 2, got {fss_runs!r}")
    if isinstance(n_bootstrap, bool) or not isinstance(n_bootstrap, int) or n_bootstrap < 2:
        raise ParameterError(f"n_bootstrap: must be an integer >= 2, got {n_bootstrap!r}")
    return sizes


#: The contact models a study compares (:attr:`condperc.Params.contact_model`).
CONTACT_MODELS = ("sliding", "welded")


def _check_models(contact_models) -> tuple[str, ...]:
    models = (contact_models,) if isinstance(contact_models, str) else tuple(contact_models)
    if not models or len(set(models)) != len(models) or not set(models) <= set(CONTACT_MODELS):
        raise ParameterError(f"contact_models: each of {', '.join(CONTACT_MODELS)} at most "
                             f"once, got {contact_models!r}")
    return models


#: What a study writes in its folder: the report, its figures and one folder per model.
STUDY_NAMES = ("report.md", "report.html", "report.json", "figures", ".lock", *CONTACT_MODELS)


def _check_study_folder(out: Path) -> None:
    """Refuse a non-empty ``out`` that holds anything a study does not write.

    A report without the ensembles it came from (``<model>/paper/`` or
    ``<model>/gold/`` with their manifest) is a user's file of the same
    name, and is refused too.
    """

    if not out.is_dir():
        return
    try:
        names = [e.name for e in out.iterdir() if not fnmatch.fnmatch(e.name, TEMPORARY_GLOB)]
    except OSError as exc:
        raise InputFileError(f"{out}: cannot read the output folder "
                             f"({exc.strerror or exc})") from None
    foreign = [n for n in sorted(names) if n not in STUDY_NAMES]
    ensembles = any((out / m / n / "manifest.json").is_file()
                    for m in CONTACT_MODELS for n in ("paper", "gold"))
    reports = [n for n in sorted(names) if n.startswith("report.")]
    if foreign or (reports and not ensembles):
        raise CondpercError(f"{out}: is not empty and is not a condperc paper-study folder "
                            f"(it holds {(foreign or reports)[0]!r}); choose another output "
                            "folder")


def run_paper_study(*, runs: int = 500, size: int = 20, sizes=(16, 32, 64),
                    fss_runs: int | None = None, fss_boundary: str = "free",
                    fss_t_max: float = 30.0, n_bootstrap: int = 200,
                    contact_models=CONTACT_MODELS,
                    out: str | os.PathLike = "paper", rng: int = 1, workers: int | None = None,
                    client=None, progress: bool = False, force: bool = False) -> PaperStudy:
    """Reproduce the paper's numerical study and write ``out/report.md`` and ``.html``.

    Parameters
    ----------
    runs : int
        Ensemble size of the main studies (the paper: 500).
    size : int
        Linear size of the main studies' arrays (default 20 x 20; the paper
        does not give its size).
    sizes : sequence of int
        Array sizes L (L x L) of the finite-size-scaling part; empty to skip it.
    fss_runs : int, optional
        Ensemble size of each finite-size-scaling point (default: ``runs``,
        divided by 4 for sizes above 32, at least 20).
    fss_boundary, fss_t_max : str, float
        Boundary and last etch time of the finite-size-scaling ensembles.
        With the paper's rigid ring and t <= 13 condperc's arrays hardly
        span (the ring pins the edge wires and the clusters between them),
        so no onset can be located; the default goes beyond the paper, with
        a free boundary etched to t = 30, and the report says so.
    n_bootstrap : int
        Bootstrap resamples of the runs behind the errors of the data
        collapse (:func:`condperc.scaling.fit_collapse`), at least 2.
    contact_models : sequence of {"sliding", "welded"}
        The contact models whose studies are set side by side (default both:
        every ensemble is run once per model, on the same wire lengths).
    out : path
        Report folder; each ensemble is a resumable experiment folder inside,
        ``out/<model>/<preset>`` and ``out/<model>/size-<L>``.
    rng : int
        Root seed of every ensemble.
    workers, client
        As :func:`condperc.run_experiment`.
    progress : bool
        Progress bars on stderr.
    force : bool
        Accept fewer runs than an ensemble folder inside ``out`` holds (as
        :func:`condperc.run_experiment`); without it such a folder is refused.

    Returns
    -------
    PaperStudy
        ``analyses[model][preset]``, ``collapse[model]``, ``size_onsets[model]``
        and ``numbers`` (``report.json``: ``numbers[model][preset]``).

    Raises
    ------
    ParameterError
        For bad sizes, runs or contact models.
    CondpercError
        If ``out`` holds something other than a study, or fewer runs are asked
        for than an ensemble inside it holds (without ``force``).

    See Also
    --------
    condperc.audit.paper_audit : The paper's arithmetic.
    condperc.run_experiment : Each ensemble.

    Examples
    --------
    A study of a few minutes on small arrays (``condperc paper`` runs the
    paper's 500 runs):

    >>> import tempfile
    >>> from condperc.study import run_paper_study
    >>> study = run_paper_study(runs=3, size=6, sizes=(5, 6), fss_runs=2,
    ...                         out=tempfile.mkdtemp())  # doctest: +SKIP
    >>> (study.out / "report.md").exists()  # doctest: +SKIP
    True
    """

    sizes = _check_study_args(runs, sizes, fss_runs, n_bootstrap)
    models = _check_models(contact_models)
    if isinstance(size, bool) or not isinstance(size, int) or size < 3:
        raise ParameterError(f"size: must be an integer >= 3, got {size!r}")
    # every ensemble's parameters are built (and so validated) before anything is written
    fss_params = {(m, L): preset("paper", rows=L, cols=L, boundary=fss_boundary,
                                 t_max=fss_t_max, contact_model=m)
                  for m in models for L in sizes}
    _check_study_folder(Path(out))
    out = make_folder(out)
    figs = make_folder(out / "figures")

    analyses: dict[str, dict] = {}
    collapse: dict[str, Any] = {}
    size_onsets: dict[str, dict] = {}
    numbers: dict[str, Any] = {"contact_models": list(models)}
    for m in models:
        model_out = make_folder(out / m)
        analyses[m] = {}
        for name in ("paper", "gold"):
            res = run_experiment(preset(name, rows=size, cols=size, contact_model=m),
                                 runs=runs, rng=rng, out=model_out / name,
                                 workers=workers, client=client, progress=progress,
                                 figures=True, force=force)
            analyses[m][name] = analyse(name, res)

        collapse[m], size_onsets[m], fss_results = None, {}, {}
        times = None
        if len(sizes) >= 2:

            crossings = []
            for L in sizes:
                n = fss_runs or max(20, runs if L <= 32 else runs // 4)
                res = run_experiment(fss_params[m, L], runs=n, rng=rng,
                                     out=model_out / f"size-{L}", workers=workers,
                                     client=client, progress=progress, figures=False,
                                     force=force)
                fss_results[L] = res
                crossings.append(res.dataset["spans"].values.astype(float))
                times = res.times
                p_span = res.summary["p_span"].to_numpy()
                size_onsets[m][L] = _fit({}, "onset", scaling.fit_onset, res.times, p_span,
                                         sigma=_binomial_sigma(p_span, n),
                                         absolute_sigma=True)
            try:
                collapse[m] = scaling.fit_collapse(list(sizes), times, crossings,
                                                    n_bootstrap=n_bootstrap, rng=rng)
            except IllPosedFitError as exc:
                collapse[m] = str(exc)
        _figures(make_folder(figs / m), m, analyses[m], fss_results, collapse[m])
        t_range = (float(times[0]), float(times[-1])) if times is not None else (
            -math.inf, math.inf)
        spacing = float(np.min(np.diff(times))) if times is not None and len(times) > 1 else 1.0
        numbers[m] = _numbers(analyses[m], collapse[m], size_onsets[m], t_range, spacing)
    _models_figure(figs / "models.png", analyses)
    study = PaperStudy(out, analyses, collapse, size_onsets, numbers)
    _write_report(study, runs, size, sizes, fss_boundary, fss_t_max)
    return study


# -- figures -----------------------------------------------------------------

def _savefig(fig, path: Path, caption: str):

    save_figure(fig, path, caption=caption)


def _fig_p(name, a, col, fit, ylabel, paper_val, sym):
    """P or S against the contact probability p, with the paper's fit (its Figs. 7, 8)."""

    s = a.result.summary
    p = s["p_contact"].to_numpy()
    with style():
        ax = new_axes()
        ax.plot(p, s[col], "o", color=OKABE_ITO["blue"], label="condperc")
        if col == "p_span":
            ax.plot(p, s["strength"], "s", mfc="none", color=OKABE_ITO["orange"],
                    label="strength P∞")
        if fit is not None:
            pp = np.linspace(p.min(), p.max(), 300)
            if sym == "β":
                yy = fit.amplitude * np.maximum(pp - fit.p_c, 0) ** fit.exponent
                sel = np.ones_like(pp, dtype=bool)
            else:
                sel = pp < fit.p_c
                yy = fit.amplitude * np.abs(pp - fit.p_c) ** (-fit.exponent)
            ax.plot(pp[sel], yy[sel], "--", color=OKABE_ITO["vermillion"],
                    label=f"fit {sym} = {fit.exponent:.2f} ± {fit.exponent_err:.2f}, "
                          f"p_c = {fit.p_c:.3f}")
        elif sym == "β" and not np.any(s["p_span"] > 0):
            note(ax, f"no run spans by t = {s['t'].iloc[-1]:g}: nothing to fit")
        ax.set_xlabel("contact probability p (fraction of neighbour pairs)")
        ax.set_ylabel(ylabel)
        ax.set_title(f"{'Fig. 7' if sym == 'β' else 'Fig. 8'}, {name} "
                     f"(paper: {sym} = {paper_val})")
        ax.legend(loc="upper left")
    return ax.figure


def _figures(figs: Path, model: str, analyses, fss_results, collapse):
    """The paper's figures for one contact model, in ``figs``."""

    # Fig. 4: a 5 x 5 array etched to t_max = 3
    small = preset("paper", rows=5, cols=5, t_max=3.0, contact_model=model)
    run5 = simulate_etch(small, rng=4, times=[1.0, 2.0, 3.0])
    _savefig(plot_snapshots(run5, [1.0, 2.0, 3.0])[0].figure, figs / "fig4_5x5.png",
             f"The paper's Fig. 4: a 5 x 5 array, paper preset, {model} contacts, "
             "at t = 1, 2, 3.")

    for name, a in analyses.items():
        res = a.result
        d = (f"{res.dataset.sizes['run']} runs of a {res.params.rows} x {res.params.cols} "
             f"array, {name} preset, {model} contacts")
        if res.example_run is not None:
            wanted = [t for t in (3.0, 6.0, 8.0, 13.0) if np.any(np.isclose(res.times, t))]
            _savefig(plot_snapshots(res, wanted or None, run=0)[0].figure,
                     figs / f"fig5_{name}.png",
                     f"The paper's Fig. 5: run 0 of {d} at the paper's snapshot times.")
        ax = plot_spanning(res, fit=a.onset)
        with style():
            ax.set_title(f"Fig. 6, {name} preset, {model} (paper: t_c = "
                         f"{PAPER_ONSET['t_c']:g}, x = {PAPER_ONSET['exponent']:g})")
        _savefig(ax.figure, figs / f"fig6_{name}.png",
                 f"The paper's Fig. 6: spanning probability against etch time, {d}, with "
                 "the onset fit P = a (t - t_c)^x where it is well-posed.")
        for fname, col, fit, ylabel, paper_val, sym in (
            ("fig7", "p_span", a.beta_paper, "spanning probability P_span", 2.1, "β"),
            ("fig8", "mean_size", a.gamma, "mean cluster size S (wires)", 0.57, "γ"),
        ):
            _savefig(_fig_p(f"{name} preset, {model}", a, col, fit, ylabel, paper_val, sym),
                     figs / f"{fname}_{name}.png",
                     f"The paper's {'Fig. 7' if sym == 'β' else 'Fig. 8'}: {ylabel} against "
                     f"the contact probability, {d}, with the paper's {sym} fit.")
        _savefig(conductance_figure(res), figs / f"conductance_{name}.png",
                 f"Conductance G(t) and the current at the bias, {d}.")

    if fss_results:
        t_all = next(iter(fss_results.values())).times
        good = (collapse is not None and not isinstance(collapse, str)
                and collapse_ok(dict(t_c=[collapse.p_c, collapse.p_c_err],
                                     nu=[collapse.nu, collapse.nu_err],
                                     chi2_per_dof=collapse.chi2_per_dof,
                                     t_range=(t_all[0], t_all[-1]))))
        with style():
            fig = new_figure(2.0 if good else 1.0, 0.8)
            axes = fig.subplots(1, 2) if good else [fig.add_subplot()]
        plot_fss(fss_results, ax=axes[0])
        if good:
            plot_fss(fss_results, ax=axes[1], collapse=collapse)
        else:
            why = ("no collapse" if collapse is None or isinstance(collapse, str) else
                   f"no collapse with a finite t_c (best fit: t_c = {collapse.p_c:.3g}, "
                   f"ν = {collapse.nu:.3g}, χ²/dof = {collapse.chi2_per_dof:.1f})")
            with style():
                axes[0].set_title(f"{axes[0].get_title()}\n{why}")
        _savefig(fig, figs / "fss.png",
                 f"Spanning probability against etch time for several array sizes, {model} "
                 "contacts" + (", and their data collapse." if good
                               else " (they do not collapse)."))


def _models_figure(path: Path, analyses) -> None:
    """P_span, p, the largest cluster and S against t for every model, paper preset."""

    colours = {"sliding": OKABE_ITO["blue"], "welded": OKABE_ITO["vermillion"]}
    res = next(iter(analyses.values()))["paper"].result
    panels = (("p_span", "spanning probability P_span"),
              ("p_contact", "contact probability p"),
              ("largest_fraction", "largest cluster / wires"),
              ("mean_size", "mean cluster size S (wires)"))
    with style():
        fig = new_figure(2.0, 1.5)
        axes = fig.subplots(2, 2).ravel()
        for ax, (col, label) in zip(axes, panels, strict=True):
            for m, by_preset in analyses.items():
                s = by_preset["paper"].result.summary
                ax.plot(s["t"], s[col], "o-", ms=3, color=colours[m], label=m)
            ax.axvspan(0, 13, color="0.93", zorder=0)
            ax.set_xlabel(time_label(res.params))
            ax.set_ylabel(label)
        axes[0].legend(loc="upper left", title="contacts")
        fig.suptitle(f"{res.dataset.sizes['run']} runs of a {res.params.rows} x "
                     f"{res.params.cols} array, paper preset, same wire lengths in both "
                     "models (grey: the paper's window t <= 13)")
    _savefig(fig, path, "The contact models side by side: P_span(t), p(t), the largest "
             "cluster and the mean cluster size S(t), paper preset.")


# -- numbers and report ----------------------------------------------------------

def _val(fit, attr="exponent"):
    if fit is None:
        return None
    return [float(getattr(fit, attr)), float(getattr(fit, attr + "_err"))]


def _numbers(analyses, collapse, size_onsets, t_range=(-math.inf, math.inf),
             spacing: float = 1.0) -> dict:
    out: dict[str, Any] = {}
    for name, a in analyses.items():
        r = a.relations
        out[name] = dict(
            t_c=_val(a.onset, "t_c"), onset_exponent=_val(a.onset),
            beta_paper_method=_val(a.beta_paper), beta_strength=_val(a.beta_strength),
            gamma=_val(a.gamma),
            p_c_from_gamma=_val(a.gamma, "p_c"),
            relations=None if r is None else dict(Delta=[r.gap, r.gap_err],
                                                  alpha=[r.alpha, r.alpha_err],
                                                  nu=[r.nu, r.nu_err],
                                                  delta=[r.delta, r.delta_err]),
            problems=a.problems,
            p_span_final=float(a.result.summary["p_span"].iloc[-1]),
            clumping=_clumping(a.result.summary),
            p_contact_final=float(a.result.summary["p_contact"].iloc[-1]),
        )
    if collapse is not None and not isinstance(collapse, str):
        out["fss"] = dict(t_c=[collapse.p_c, collapse.p_c_err], nu=[collapse.nu, collapse.nu_err],
                          chi2_per_dof=collapse.chi2_per_dof, sizes=list(collapse.sizes),
                          t_range=list(t_range), n_bootstrap=collapse.n_bootstrap)
    elif isinstance(collapse, str):
        out["fss"] = dict(problem=collapse)
    out["onset_by_size"] = {str(L): _val(f, "t_c") for L, f in size_onsets.items()}
    out["onset_spacing"] = spacing
    return out


def _clumping(summary) -> dict:
    """First contacts and final clumping, read off an experiment's summary."""
    p = summary["p_contact"].to_numpy()
    first = int(np.argmax(p > 0)) if np.any(p > 0) else len(p) - 1
    return dict(first_contact_t=float(summary["t"].iloc[first]), first_p=float(p[first]),
                last_p=float(p[-1]),
                last_largest_fraction=float(summary["largest_fraction"].iloc[-1]))


def _fmt(pair, digits=2):
    if pair is None:
        return "ill-posed"
    v, e = pair
    if not math.isfinite(e):
        return f"{v:.{digits}f}"
    return f"{v:.{digits}f} ± {e:.{digits}f}"


def _side_by_side(analyses) -> tuple[list[str], list[list[str]]]:
    """What the arrays do in each model (paper preset) at t = 13 and at the last time."""
    models = list(analyses)
    times = []
    for m in models:
        t = analyses[m]["paper"].result.summary["t"].to_numpy()
        times += [x for x in (13.0, float(t[-1])) if np.any(np.isclose(t, x))]
    times = sorted(set(times))
    header = ["quantity (paper preset)", *[f"{m}, t = {t:g}" for t in times for m in models]]
    rows = []
    for col, label, fmt in (("p_span", "spanning probability P_span", "{:.2f}"),
                            ("p_contact", "contact probability p", "{:.3f}"),
                            ("largest_fraction", "largest cluster / wires", "{:.3f}"),
                            ("mean_size", "mean cluster size S (wires)", "{:.1f}"),
                            ("conductance_mean_S", "mean conductance G (µS)", "{:.1f}")):
        row = [label]
        for t in times:
            for m in models:
                s = analyses[m]["paper"].result.summary
                hit = np.flatnonzero(np.isclose(s["t"].to_numpy(), t))
                if hit.size == 0:
                    row.append("-")
                    continue
                v = float(s[col].iloc[hit[0]])
                row.append(fmt.format(v * 1e6 if col == "conductance_mean_S" else v))
        rows.append(row)
    return header, rows


def _write_report(study: PaperStudy, runs: int, size: int, sizes, fss_boundary: str,
                  fss_t_max: float) -> None:
    models = list(study.analyses)
    rep = Report("condperc: the paper's numerical study (Silverberg 2008, arXiv:0810.3048)")
    rep.paragraph(f"{runs} etch runs of a {size} x {size} array per preset and contact model "
                  f"({' and '.join(models)}), etch times 1..13; "
                  "the paper preset uses the constants as printed, the gold preset the "
                  "corrected ones (E = 78 GPa, A = 2.5e-19 J) with v0 matched to the onset. "
                  "Sliding contacts (every wire its own cantilever, contacts that stick but "
                  "slide) are the paper's model; welded contacts (every bundle one rigid "
                  "body) are the comparison. Both models run on the same wire lengths.")

    first = next(iter(study.analyses[models[0]].values())).result
    rep.paragraph(f"condperc {__version__}, root seed {first.rng}; each ensemble is a "
                  "resumable experiment folder beside this report (its params.toml holds "
                  "every parameter).")
    rep.heading("The paper's arithmetic")
    rep.code(audit_table(paper_audit()))
    rep.heading("The contact models side by side")
    rep.figure("figures/models.png", "P_span, p, the largest cluster and S against t, "
               "paper preset, one curve per contact model")
    rep.table(*_side_by_side(study.analyses))
    n = study.numbers
    for m in models:
        rep.heading(f"Fig. 4: a 5 x 5 array at t_max = 3, {m} contacts")
        rep.figure(f"figures/{m}/fig4_5x5.png", f"5 x 5 array, paper preset, {m}, t = 1, 2, 3")
        for name in study.analyses[m]:
            rep.heading(f"Fig. 5: snapshots, {name} preset, {m} contacts")
            rep.figure(f"figures/{m}/fig5_{name}.png", f"{name} preset, {m}, at t = 3, 6, 8, "
                       "13; contacts as segments, the largest cluster highlighted")
            rep.heading(f"Figs. 6-8, {name} preset, {m} contacts")
            rep.figure(f"figures/{m}/fig6_{name}.png", "P against t with the fit P ∝ (t - t_c)^x")
            rep.figure(f"figures/{m}/fig7_{name}.png", "P against p with the β fit")
            rep.figure(f"figures/{m}/fig8_{name}.png", "S against p with the γ fit")
            rep.figure(f"figures/{m}/conductance_{name}.png", "G(t) and the I-t curve of the "
                       "proposed etching experiment")
            if n[m][name]["problems"]:
                rep.bullets([f"{k}: {v}" for k, v in n[m][name]["problems"].items()])
    rep.heading("Exponents, side by side")
    cols = [(m, k) for m in models for k in study.analyses[m]]
    header = ["quantity", "paper", *[f"condperc, {k} preset, {m} (paper's method)"
                                     for m, k in cols], "exact 2D percolation"]
    rows = [["t_c (onset fit)", "4", *[_fmt(n[m][k]["t_c"]) for m, k in cols], "-"],
            ["x (onset exponent)", "2.8", *[_fmt(n[m][k]["onset_exponent"]) for m, k in cols],
             "-"]]
    exact = EXACT_2D_EXPONENTS
    for sym, key in (("β", "beta"), ("γ", "gamma")):
        src = "beta_paper_method" if key == "beta" else "gamma"
        rows.append([sym, f"{PAPER_EXPONENTS[key]}", *[_fmt(n[m][k][src]) for m, k in cols],
                     f"{exact[key]:.4f}"])
    rows.append(["β from the strength P∞", "-", *[_fmt(n[m][k]["beta_strength"])
                                                 for m, k in cols], f"{exact['beta']:.4f}"])
    for sym, key, rel in (("Δ", "Delta", "Delta"), ("α", "alpha", "alpha"), ("ν", "nu", "nu"),
                          ("δ", "delta", "delta")):
        rows.append([sym, f"{PAPER_EXPONENTS[key]}",
                     *[_fmt(None if n[m][k]["relations"] is None else n[m][k]["relations"][rel])
                       for m, k in cols], f"{exact[key]:.4f}"])
    rep.table(header, rows)
    rep.heading("Finite-size scaling")
    rep.paragraph(f"Ensembles of L x L arrays, {fss_boundary} boundary, etched to "
                  f"t = {fss_t_max:g}" + ("" if (fss_boundary, fss_t_max) == ("rigid", 13.0)
                                          else " (beyond the paper's rigid ring and t <= 13, "
                                          "within which condperc's arrays hardly span)") + ".")
    for m in models:
        fss = n[m].get("fss")
        if fss and "t_c" in fss:
            verdict = ("a good collapse" if collapse_ok(fss) else
                       "the curves do NOT collapse onto one curve with a finite t_c inside "
                       "the etch and a plausible nu (chi2/dof, errors or the values "
                       "themselves are off), so these are not estimates of t_c and nu")
            rep.paragraph(f"{m} contacts: data collapse of P_span(t) over L = "
                          f"{', '.join(map(str, sizes))}: t_c = {_fmt(fss['t_c'])}, "
                          f"ν = {_fmt(fss['nu'])}, χ²/dof = {fss['chi2_per_dof']:.2f} "
                          f"(errors from {fss['n_bootstrap']} bootstrap resamples of the "
                          f"runs): {verdict}. Exact 2D percolation has ν = 4/3 = 1.333.")
            rep.figure(f"figures/{m}/fss.png", f"P_span(t) for several sizes, {m} contacts")
        elif fss:
            rep.paragraph(f"{m} contacts: the collapse is ill-posed: {fss['problem']}")
        else:
            rep.paragraph(f"{m} contacts: skipped (fewer than two sizes).")
        if n[m]["onset_by_size"]:
            rep.table(["L", f"t_c from the onset fit of P_span(t), {m}"],
                      [[L, _fmt(v)] for L, v in n[m]["onset_by_size"].items()])
            rep.paragraph(onset_trend(n[m]["onset_by_size"],
                                      spacing=n[m].get("onset_spacing", 1.0)))
    rep.heading("Where the paper and condperc differ, and why")
    rep.bullets(_differences(n, size))
    atomic_write_text(study.out / "report.md", rep.to_markdown())
    # figures inline: the page stands alone
    atomic_write_text(study.out / "report.html", rep.to_html(base=study.out))
    atomic_write_text(study.out / "report.json", json.dumps(n, indent=1))


def collapse_ok(fss: dict) -> bool:
    """Whether a data collapse is usable.

    chi2/dof of order 1, finite errors smaller than the values, t_c inside the
    etch times measured, and 0.1 < nu < 10 (outside that range the scaled
    variable hardly depends on L, and any set of curves "collapses").
    """
    t_c, t_err = fss["t_c"]
    nu, nu_err = fss["nu"]
    t_lo, t_hi = fss.get("t_range", (-math.inf, math.inf))
    return (fss["chi2_per_dof"] < 3 and math.isfinite(t_err) and math.isfinite(nu_err)
            and nu_err < nu and t_err < 0.25 * abs(t_c) and t_lo <= t_c <= t_hi
            and 0.1 < nu < 10)


def onset_trend(onsets: dict, *, spacing: float = 1.0) -> str:
    """One sentence on whether the fitted onset settles as the array grows.

    Parameters
    ----------
    onsets : dict
        ``{L: (t_c, t_c_err) or None}``, the onset fit of each size.
    spacing : float, optional
        Spacing of the etch times at which P_span was sampled.  An onset
        cannot be located better than the interval between two samples, so
        each error is taken as at least ``spacing / sqrt(12)`` (the standard
        deviation of a point anywhere in that interval): a fit that lands
        exactly on a sample reports an error of 0, which would make any
        difference between sizes look like hundreds of standard deviations.

    Examples
    --------
    >>> print(onset_trend({8: (10.0, 0.0), 24: (13.0, 0.0)}))  # doctest: +NORMALIZE_WHITESPACE
    t_c does not settle: it grows from 10.00 at L = 8 to 13.00 at L = 24 (7 sigma), so in
    this model the onset of spanning moves with the array size.
    """
    # An onset known to worse than one sample spacing says nothing about a
    # trend: such sizes are named, not used.
    floor = spacing / math.sqrt(12.0)
    known = [(int(L), (v[0], max(v[1], floor))) for L, v in onsets.items()
             if v is not None and v[1] <= spacing]
    vague = [str(L) for L, v in onsets.items() if v is None or v[1] > spacing]
    note = (f" (L = {', '.join(vague)}: onset not determined to one etch-time unit, "
            "left out)" if vague else "")
    if len(known) < 2:
        return "Too few sizes with a well-determined onset to tell whether t_c settles" + (
            note + ".")
    (l0, (t0, e0)), (l1, (t1, e1)) = known[0], known[-1]
    gap = t1 - t0
    sigma = math.hypot(e0, e1)
    word = "grows" if gap > 0 else "falls"
    if abs(gap) > 3 * sigma:
        return (f"t_c does not settle: it {word} from {t0:.2f} at L = {l0} to {t1:.2f} at "
                f"L = {l1} ({abs(gap) / sigma:.0f} sigma), so in this model the onset of "
                f"spanning moves with the array size{note}.")
    if abs(gap) <= sigma:
        return (f"t_c settles within the errors: {t0:.2f} ± {e0:.2f} at L = {l0}, "
                f"{t1:.2f} ± {e1:.2f} at L = {l1}{note}.")
    return (f"Undecided: t_c {word} from {t0:.2f} ± {e0:.2f} at L = {l0} to {t1:.2f} ± "
            f"{e1:.2f} at L = {l1} ({abs(gap) / sigma:.1f} sigma){note}; more runs or sizes "
            "are needed to tell whether it settles.")


def _differences(n, size: int) -> list[str]:
    models = n["contact_models"]
    first = n[models[0]]
    items = [
        "The paper's tip force (44 pN) is ten times what its Eq. 6 gives (4.42 pN); its "
        "deflection (19 nm) used the correct force. Its Young's modulus (7.8e7 Pa) is 1000x "
        "too small; with the real modulus the same clumping needs 2.5x longer wires (the "
        "gold preset), on a rescaled time axis: the two presets have the same "
        "dimensionless group lambda(t), the same physics. Their runs differ only through "
        "floating-point round-off, which snap cascades amplify: "
        f"mean p at the last time {first['paper']['p_contact_final']:.4f} (paper) against "
        f"{first['gold']['p_contact_final']:.4f} (gold), {models[0]} contacts.",
        f"Critical exponents cannot be read from P(t) or P(p) of one {size} x {size} array: "
        "P_span is a finite-size crossing function, and the exponent of its rise is not β. "
        "Reparametrising p(t) cannot change exponents. The paper's β = 2.1 and γ = 0.57 "
        "are fit artefacts of that kind; exact 2D percolation has β = 5/36, γ = 43/18.",
        "The paper's scaling relations are arithmetically consistent with its β and γ "
        "(Δ = 2.67, α = -2.77, ν = 2.39, δ = 1.27), but inherit their error.",
    ]
    for m in models:
        nm = n[m]
        c = nm["paper"]["clumping"]
        if all(nm[k]["p_span_final"] == 0 for k in ("paper", "gold")):
            items.append(f"With {m} contacts condperc's arrays do not span at all within the "
                         "paper's window (rigid ring, t <= 13): P_span = 0 in every run, so "
                         "the paper's onset fit (t_c = 4, x = 2.8) and its β fit have nothing "
                         f"to fit. Contacts first appear at t = {c['first_contact_t']:g} "
                         f"(p = {c['first_p']:.3f}); at the last time p = {c['last_p']:.3f} "
                         "and the largest cluster holds "
                         f"{c['last_largest_fraction']:.1%} of the wires on average.")
        else:
            items.append(f"With {m} contacts P_span at the last time is "
                         f"{nm['paper']['p_span_final']:.2f} (paper preset); contacts first "
                         f"appear at t = {c['first_contact_t']:g} (p = {c['first_p']:.3f}), "
                         f"and the largest cluster holds {c['last_largest_fraction']:.1%} of "
                         "the wires at the last time. The paper's onset t_c = 4 is not seen.")
        fss = nm.get("fss", {})
        if "nu" in fss and collapse_ok(fss):
            items.append(f"{m} contacts: finite-size scaling over array sizes gives ν = "
                         f"{_fmt(fss['nu'])}; 2D percolation has ν = 4/3. Mechanical clumping "
                         "is correlated (bundles, not independent bonds), so agreement is not "
                         "guaranteed.")
        elif "nu" in fss:
            items.append(f"{m} contacts: the spanning curves of different sizes do not "
                         "collapse onto one curve with a fixed t_c: "
                         + onset_trend(nm["onset_by_size"],
                                       spacing=nm.get("onset_spacing", 1.0)) +
                         " An ordinary percolation transition at a finite t_c would give a "
                         "settling t_c and a good collapse; neither is seen at L <= "
                         f"{max(fss['sizes'])}.")
    return items
