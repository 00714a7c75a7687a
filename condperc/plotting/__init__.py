"""Figures of condperc results (matplotlib, imported on demand).

Every figure the command line writes comes from one of these functions, and
a notebook calls the same ones.  Each takes a result object or the folder it
was saved in, draws into ``ax`` (a new figure one journal column wide if
omitted) and returns the Axes it drew on.

The ensemble (an :class:`~condperc.ExperimentResult` or its folder)
    :func:`plot_conductance`
        G(t): single runs, the 10-90 % band, median and mean, linear or log,
        with the current at the bias on a second axis.
    :func:`plot_spanning`
        P_span(t) with its 95 % Wilson band and the onset fit, when the fit
        is well-posed (:func:`onset_fit_problem`).
    :func:`plot_cluster_sizes`
        Fraction of wires in clusters of each size over the etch.
    :func:`plot_fss`
        P_span(t) for several array sizes, or their data collapse.
The array (an :class:`~condperc.EtchRun`, or a run of an experiment)
    :func:`plot_array`
        One etch time: tips, contacts, electrodes, the spanning or the
        largest cluster, a scale bar.
    :func:`plot_snapshots`
        Several etch times side by side (returns one Axes per time), chosen
        by :func:`snapshot_times`.
    :func:`plot_current_map`
        The contacts coloured by the current through each, from the circuit
        solution.
    :func:`save_movie`
        The etch as a GIF (and MP4 with ffmpeg), beside its G(t) curve.
A lab comparison (a :class:`~condperc.labdata.LabFit`)
    :func:`plot_lab_fit`, :func:`plot_lab_residuals`
Files
    :func:`save_figure` writes a PNG (200 dpi) and a PDF beside it,
    atomically, with a one-line caption in their metadata;
    :func:`read_caption` reads it back; :func:`load_result` reads an
    experiment folder; :func:`write_report` writes its ``report.html``
    (``condperc report DIR``).

The functions build figures with :class:`matplotlib.figure.Figure` directly
(no pyplot state), so they work under any backend, including Agg.  Colours
are the Okabe-Ito palette and ``cividis``; text is 8 pt, so a figure stays
readable at 8 cm width.
"""

from ._array import plot_array, plot_snapshots, snapshot_times
from ._current import plot_current_map
from ._data import load_result
from ._ensemble import (
    onset_fit_problem,
    plot_cluster_sizes,
    plot_conductance,
    plot_fss,
    plot_spanning,
)
from ._lab import plot_lab_fit, plot_lab_residuals
from ._movie import save_movie
from ._report import write_report
from ._style import read_caption, save_figure

__all__ = [
    "load_result",
    "onset_fit_problem",
    "plot_array",
    "plot_cluster_sizes",
    "plot_conductance",
    "plot_current_map",
    "plot_fss",
    "plot_lab_fit",
    "plot_lab_residuals",
    "plot_snapshots",
    "plot_spanning",
    "read_caption",
    "save_figure",
    "save_movie",
    "snapshot_times",
    "write_report",
]
