"""``report.html`` for an experiment folder: one self-contained page.

The page holds what a reader needs to judge the run without condperc: the
version and seed, every parameter, the per-time summary, and the figures
embedded as ``data:`` URIs with the captions stored in their metadata.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from .._io import atomic_write_text
from .._report import Report
from ..units import format_si
from ._data import load_result
from ._figures import draw_all
from ._style import read_caption

__all__ = ["write_report"]

#: Figures of an experiment folder, in the order the report shows them.
FIGURES = ("p_span.png", "conductance.png", "cluster_sizes.png", "snapshots.png",
           "current_map.png", "etch.gif")


def _summary_rows(summary):

    rows = []
    for r in summary.itertuples():
        rows.append([f"{r.t:g}", f"{r.p_span:.3f}", f"[{r.p_span_low:.3f}, {r.p_span_high:.3f}]",
                     f"{r.p_contact:.3f}", f"{r.mean_size:.2f}",
                     format_si(r.conductance_mean_S, "S", digits=3), format_si(r.current_mean_A, "A", digits=3)])
    return rows


def _param_rows(params):
    units = {"radius": "m", "wall_gap": "m", "youngs_modulus": "Pa", "hamaker": "J",
             "contact_distance": "m", "v0": "m", "contact_resistance": "Ω",
             "electrode_resistance": "Ω", "bias_voltage": "V", "poor_contact_resistance": "Ω",
             "wire_resistivity": "Ω m"}
    rows = []
    for k, v in params.to_dict().items():
        if k in units and isinstance(v, (int, float)) and not isinstance(v, bool):
            rows.append([k, format_si(float(v), units[k], digits=4)])
        else:
            rows.append([k, str(v)])
    return rows


def write_report(folder: str | os.PathLike, *, out: str | os.PathLike | None = None,
                 redraw: bool = False) -> Path:
    """Write ``report.html`` for the experiment in ``folder``; return its path.

    Parameters
    ----------
    folder : path
        An output folder of ``condperc run`` (or ``run_experiment(out=...)``).
    out : path, optional
        Where to write the page (default ``folder/report.html``).
    redraw : bool
        Draw the figures again even when ``folder/figures`` has them.

    Raises
    ------
    InputFileError
        If ``folder`` is not a finished experiment folder.

    Notes
    -----
    Missing figures are drawn first (:func:`condperc.experiment` figures,
    into ``folder/figures``).  The page is written atomically.

    Returns
    -------
    Path
        The page written.

    See Also
    --------
    load_result : The result it reads.
    condperc.run_experiment : Writes the folder.

    Examples
    --------
    >>> import tempfile
    >>> import condperc as cp
    >>> from condperc import plotting
    >>> out = tempfile.mkdtemp()
    >>> _ = cp.run_experiment(cp.preset("paper", rows=3, cols=3, t_max=2), runs=2, rng=1, out=out)
    >>> plotting.write_report(out).name
    'report.html'
    """

    folder = Path(folder)
    result = load_result(folder)
    figs = folder / "figures"
    if redraw or not all((figs / n).exists() for n in FIGURES[:3]):
        draw_all(result, figs)
    info = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    p = result.params
    runs = result.dataset.sizes["run"]
    rep = Report(f"condperc: {runs} runs of a {p.rows} × {p.cols} array ({p.material}, "
                 f"{p.boundary} boundary)")
    ident = info.get("identity", {})
    rep.table(["this run", ""], [
        ["condperc version", str(ident.get("condperc", info.get("condperc", "?")))],
        ["seed", str(result.rng)],
        ["runs", str(runs)],
        ["etch times", f"{result.times[0]:g} .. {result.times[-1]:g} ({result.times.size} "
                       "snapshots)"],
        ["circuit backend", str(ident.get("backend", "?"))],
        ["folder", str(folder.resolve())],
    ])
    rep.paragraph("Etch time t is in the model's units: one unit exposes v0 = "
                  f"{p.v0 * 1e9:.3g} nm of wire (L_k = v0 t s_k).")
    rep.heading("Summary")
    rep.table(["t", "P_span", "95 % interval", "p", "S", "G mean", "I mean"],
              _summary_rows(result.summary))
    rep.heading("Figures")
    for name in FIGURES:
        path = figs / name
        if not path.exists():
            continue
        caption = read_caption(path) if path.suffix == ".png" else (
            "Run 0's etch, frame by frame, beside its conductance G(t).")
        rep.figure(f"figures/{name}", caption or name)
    rep.heading("Parameters")
    rep.table(["parameter", "value"], _param_rows(p))
    target = Path(out) if out is not None else folder / "report.html"
    atomic_write_text(target, rep.to_html(base=folder))
    return target
