"""Figures of condperc results (matplotlib, imported on demand).

Array snapshots (the source paper's Figs. 4-5)
    :func:`plot_array`
        One etch time: tips as circles at their displaced positions,
        contacts as segments, the largest cluster highlighted.
    :func:`plot_snapshots`
        Several etch times side by side, as one :class:`matplotlib.figure.Figure`.

The functions build figures with :class:`matplotlib.figure.Figure` directly
(no pyplot state), so they work under any backend, including Agg.
"""

from ._array import plot_array, plot_snapshots

__all__ = ["plot_array", "plot_snapshots"]
