"""The look shared by every condperc figure, and how figure files are written.

Sizes are chosen for print: one panel is 8.5 cm wide (a journal column) with
8 pt text, so a figure stays readable when placed at 8 cm.  Colours are the
Okabe-Ito palette (distinguishable with every common colour-vision
deficiency); sequential maps are ``cividis``.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from .._io import atomic_path
from .._version import __version__

__all__ = ["COLUMN_WIDTH", "DRAFT_DPI", "DRAFT_FRAMES", "FIGURES_ENV", "OKABE_ITO", "PNG_DPI",
           "SEQUENTIAL", "draft_figures", "save_figure", "si_format", "time_label"]

#: Okabe & Ito (2008), "Color universal design": black, orange, sky blue,
#: bluish green, yellow, blue, vermillion, reddish purple.
OKABE_ITO = dict(black="#000000", orange="#E69F00", sky="#56B4E9", green="#009E73",
                 yellow="#F0E442", blue="#0072B2", vermillion="#D55E00", purple="#CC79A7")
#: Colour map for magnitudes (perceptually uniform, colour-vision-deficiency safe).
SEQUENTIAL = "cividis"
#: Width of one panel in inches (8.5 cm).
COLUMN_WIDTH = 8.5 / 2.54
#: Resolution of the PNG files.
PNG_DPI = 200
#: Environment variable that selects draft figures when set to ``draft``:
#: :func:`save_figure` writes the PNG alone at :data:`DRAFT_DPI`, without the
#: vector copy, :func:`save_movie` draws at most :data:`DRAFT_FRAMES` frames
#: at that resolution, and new figures are not laid out by matplotlib's
#: constrained layout (which takes about as long as drawing them; a label
#: may then overlap a neighbouring panel).  What is drawn is unchanged; the
#: files are smaller and quicker to write (the test suite sets it; unset,
#: every figure is written in full).
FIGURES_ENV = "CONDPERC_FIGURES"
#: Resolution of draft figures.
DRAFT_DPI = 40
#: Frames of a draft movie at most (the first and last snapshot and some between).
DRAFT_FRAMES = 4

_CYCLE = [OKABE_ITO[k] for k in ("blue", "orange", "green", "vermillion", "purple", "sky",
                                 "black", "yellow")]
_RC = {
    "font.size": 8,
    "axes.titlesize": 8,
    "axes.labelsize": 8,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "legend.fontsize": 7,
    "legend.frameon": False,
    "figure.titlesize": 9,
    "axes.linewidth": 0.6,
    "lines.linewidth": 1.2,
    "lines.markersize": 3.5,
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.03,
    "pdf.fonttype": 42,   # TrueType in the PDF: text stays text, editable and searchable
    "svg.fonttype": "none",
}


def _cycler():
    from cycler import cycler  # lazy: matplotlib loads with the first figure

    return cycler(color=_CYCLE)


@contextlib.contextmanager
def style() -> Iterator[None]:
    """Draw inside this context to get condperc's look (fonts, palette, spines)."""
    import matplotlib  # lazy: matplotlib loads with the first figure

    with matplotlib.rc_context({**_RC, "axes.prop_cycle": _cycler()}):
        yield


def plain(text) -> str:
    """``text`` to be drawn as it is: every ``$`` escaped, so matplotlib reads no mathtext.

    For strings that come from the user (a material label, a file name): an
    unbalanced ``$``, or ``_`` and ``^`` between two of them, would otherwise
    be parsed as math, and fail when the figure is drawn.
    """
    return str(text).replace("$", r"\$")


def new_axes(ax=None, *, width: float = 1.0, aspect: float = 0.75):
    """``ax``, or the axes of a new figure ``width`` columns wide (no pyplot state)."""
    if ax is not None:
        return ax
    from matplotlib.figure import Figure  # lazy: matplotlib loads with the first figure

    w = COLUMN_WIDTH * width
    return Figure(figsize=(w, w * aspect), layout=_layout()).add_subplot()


def new_figure(width: float = 1.0, height: float = 0.75):
    """A new figure ``width`` columns wide and ``height`` columns high."""
    from matplotlib.figure import Figure  # lazy: matplotlib loads with the first figure

    return Figure(figsize=(COLUMN_WIDTH * width, COLUMN_WIDTH * height), layout=_layout())


def _layout() -> str | None:
    """The layout engine of a new figure: constrained, except for drafts (:data:`FIGURES_ENV`)."""
    return None if draft_figures() else "constrained"


_PREFIXES = {-15: "f", -12: "p", -9: "n", -6: "µ", -3: "m", 0: "", 3: "k", 6: "M", 9: "G"}


def si_prefix(value: float) -> tuple[float, str]:
    """``(factor, prefix)`` so that ``value / factor`` lies in [1, 1000)."""
    if not np.isfinite(value) or value == 0:
        return 1.0, ""
    e = int(math.floor(math.log10(abs(value)) / 3) * 3)
    e = min(max(e, -15), 9)
    return 10.0**e, _PREFIXES[e]


def si_format(value: float, unit: str, digits: int = 3) -> str:
    """``0.00142, "S"`` -> ``"1.42 mS"``; zero is ``"0 S"``."""
    if value == 0 or not np.isfinite(value):
        return f"{value:g} {unit}"
    f, p = si_prefix(value)
    return f"{value / f:.{digits}g} {p}{unit}"


def si_axis(axis, unit: str, values) -> str:
    """Scale a linear axis to an SI prefix for ``values``; return the unit label ("mS").

    The data stay in SI; the tick labels are divided by the prefix factor.
    """
    from matplotlib.ticker import FuncFormatter  # lazy: matplotlib loads with the first figure

    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    top = float(np.max(np.abs(values))) if values.size else 0.0
    f, p = si_prefix(top)
    axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v / f:g}"))
    return f"{p}{unit}"


def si_log_axis(axis, unit: str, limits=None) -> None:
    """Tick labels of a log axis as SI quantities (``1 µS``, ``10 µS``, ...).

    Over a range of less than three decades the ticks are at 1, 2 and 5
    times each power of ten, so that at least two are labelled.
    """
    from matplotlib.ticker import (  # lazy: matplotlib loads with the first figure
        FuncFormatter,
        LogLocator,
        NullFormatter,
    )

    lo, hi = sorted(axis.get_view_interval() if limits is None else limits)
    few = lo > 0 and hi / lo < 1e3
    axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0) if few else (1.0,)))
    axis.set_minor_formatter(NullFormatter())
    axis.set_major_formatter(FuncFormatter(
        lambda v, _pos: si_format(v, unit, digits=3) if v > 0 else ""))


def time_label(params=None) -> str:
    """Axis label of the model's etch time, with its unit.

    Etch time has no physical unit in the model: one unit exposes ``v0`` of
    wire (``L_k = v0 t s_k``), so the label names ``v0``, and with a known
    ``etch_rate`` also the seconds one unit lasts.
    """
    if params is None or getattr(params, "v0", None) is None:
        return "etch time t (unit: v₀ of exposed length)"
    label = f"etch time t (unit: v₀ = {params.v0 * 1e9:.3g} nm of exposed length"
    rate = getattr(params, "etch_rate", 0.0) or 0.0
    if rate > 0:
        label += f" = {params.v0 / rate:.4g} s at {rate * 1e9:.3g} nm/s"
    return label + ")"


def note(ax, text: str, *, y: float = 0.5) -> None:
    """Write a boxed remark across the middle of ``ax`` (e.g. that nothing conducts)."""
    ax.text(0.5, y, text, transform=ax.transAxes, ha="center", va="center", fontsize=7.5,
            wrap=True, bbox=dict(boxstyle="round,pad=0.4", fc="white", ec="0.6", lw=0.6),
            zorder=10)


def paper_window(ax, t, t_end: float = 13.0) -> None:
    """Mark the paper's etch window t <= 13 when the data reach it."""
    t = np.asarray(t, dtype=float)
    if t.size and t.min() < t_end <= t.max():
        ax.axvline(t_end, color="0.45", ls=":", lw=0.8, zorder=0)
        ax.annotate(" paper: t ≤ 13", (t_end, 1.0), xycoords=("data", "axes fraction"),
                    ha="right" if t_end > 0.6 * t.max() else "left", va="top", fontsize=6.5,
                    color="0.35")


def draft_figures() -> bool:
    """Whether figures are written as drafts (``CONDPERC_FIGURES=draft``, see :data:`FIGURES_ENV`)."""
    return os.environ.get(FIGURES_ENV, "").strip().lower() == "draft"


def save_figure(fig, path: str | os.PathLike, *, caption: str,
                vector: str | None = "pdf", dpi: int = PNG_DPI) -> dict[str, Path]:
    """Write ``fig`` as a PNG (and a vector copy beside it), atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : path
        The PNG file (``.png``); the vector copy gets the same name with the
        suffix ``vector``.
    caption : str
        One line describing the figure, stored in the files' metadata
        (PNG ``Description``, PDF ``Subject``, SVG ``Description``).
    vector : {"pdf", "svg", None}
        Format of the vector copy, or None for none.
    dpi : int
        PNG resolution.

    Returns
    -------
    dict of str to Path
        ``{"png": ..., "pdf": ...}``: the files written.

    Notes
    -----
    Each file is written under a temporary name in its folder and renamed
    into place (:func:`condperc._io.atomic_path`), so a reader never sees
    half a figure.  With ``CONDPERC_FIGURES=draft`` in the environment the
    PNG alone is written, at ``min(dpi, 40)`` and with the figure's own
    margins (as the test suite does).

    Raises
    ------
    OutputFileError
        If a file cannot be written (the old one, if any, is kept).

    See Also
    --------
    read_caption : Reads the caption back.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from matplotlib.figure import Figure
    >>> from condperc import plotting
    >>> fig = Figure()
    >>> _ = fig.add_subplot().plot([0, 1], [0, 1])
    >>> paths = plotting.save_figure(fig, pathlib.Path(tempfile.mkdtemp()) / "line.png",
    ...                              caption="A straight line.")
    >>> sorted(paths), plotting.read_caption(paths["png"])
    (['pdf', 'png'], 'A straight line.')
    """

    from matplotlib import rc_context  # lazy: matplotlib loads with the first figure

    path = Path(path)
    # a draft keeps the figure's own margins: trimming them to the tight
    # bounding box draws the figure twice ("standard": the whole canvas)
    bbox = "tight"
    if draft_figures():
        vector, dpi, bbox = None, min(dpi, DRAFT_DPI), "standard"
    caption = " ".join(str(caption).split())
    software = f"condperc {__version__}"
    out = {}
    meta = {"png": {"Title": path.stem, "Description": caption, "Software": software},
            "pdf": {"Title": path.stem, "Subject": caption, "Creator": software},
            "svg": {"Title": path.stem, "Description": caption, "Creator": software}}
    formats = [(path.suffix.lstrip(".") or "png", path)]
    if vector is not None:
        formats.append((vector, path.with_suffix("." + vector)))
    for fmt, p in formats:
        kwargs = dict(format=fmt, metadata=meta.get(fmt), pad_inches=0.03)
        if fmt == "png":
            kwargs["dpi"] = dpi
        # style: TrueType text in the PDF; the margins as the rc setting says
        with style(), rc_context({"savefig.bbox": bbox}), atomic_path(p) as tmp:
            fig.savefig(tmp, **kwargs)
        out[fmt] = p
    return out


def read_caption(path: str | os.PathLike) -> str:
    """The caption stored in a PNG written by :func:`save_figure`.

    Parameters
    ----------
    path : str or os.PathLike
        A PNG.

    Returns
    -------
    str
        The caption, or ``""`` if it has none.

    Raises
    ------
    InputFileError
        If the file cannot be read as a PNG.

    See Also
    --------
    save_figure : Writes it.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from matplotlib.figure import Figure
    >>> from condperc import plotting
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "empty.png"
    >>> _ = plotting.save_figure(Figure(), path, caption="Nothing.", vector=None)
    >>> plotting.read_caption(path)
    'Nothing.'
    """
    from PIL import Image  # lazy: matplotlib's imaging library, with the first figure

    with Image.open(path) as img:
        return img.text.get("Description", "")
