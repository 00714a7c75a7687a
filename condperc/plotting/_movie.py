"""The etch as a movie: the array frame by frame beside its G(t) curve."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .._io import atomic_path
from ..circuit import conductance_history
from ._array import plot_array
from ._data import as_result, as_run
from ._style import (
    DRAFT_DPI,
    DRAFT_FRAMES,
    OKABE_ITO,
    draft_figures,
    new_figure,
    note,
    si_axis,
    style,
    time_label,
)

__all__ = ["save_movie"]


def _run_conductance(data, run, index, times):
    """G(t) of the drawn run at ``times``: from the experiment's dataset when there is one."""

    if not hasattr(data, "tip_positions") and not str(data).endswith(".npz"):
        ds = as_result(data).dataset
        if index is not None and index in ds["run"].values:
            g = ds["conductance_S"].sel(run=index)
            return np.interp(times, ds["t"].values, g.values)

    return np.asarray(conductance_history(run, times=times, params=run.params).conductance,
                      dtype=float)


def save_movie(data, path: str | os.PathLike, *, run: int | None = None, times=None, fps: float = 2.0,
               width_px: int = 960, mp4: bool = True) -> dict[str, Path]:
    """Write the etch of one run as an animated GIF (and an MP4 when ffmpeg is installed).

    Each frame shows the array at one snapshot time (as :func:`plot_array`)
    beside the run's conductance G(t), with a cursor at the frame's time.

    Parameters
    ----------
    data : EtchRun, ExperimentResult or path
    path : path
        The GIF (``.gif``); the MP4 gets the same name with ``.mp4``.
    run : int, optional
        Which run of an experiment (as :func:`plot_array`).
    times : sequence of float, optional
        Frame times (default: every snapshot time of the run; for a draft,
        at most ``DRAFT_FRAMES`` of them, evenly spread from the first to the last).
    fps : float
        Frames per second.
    width_px : int
        Width of the movie in pixels (at least 800).
    mp4 : bool
        Also write an MP4 when ffmpeg is available.

    Returns
    -------
    dict of str to Path
        ``{"gif": ...}`` and, with ffmpeg, ``{"mp4": ...}``.  Without
        ffmpeg, ``{"note": ...}`` holds a one-line explanation instead.

    Notes
    -----
    Files are written to a temporary name and renamed into place.  With
    ``CONDPERC_FIGURES=draft`` in the environment the frames are drawn at
    40 dpi whatever ``width_px``, and by default at most 4 of the snapshots
    are shown (as the test suite does).

    Raises
    ------
    CondpercError
        If ``data`` is not a result, a run or the folder of one.
    OutputFileError
        If a file cannot be written.

    See Also
    --------
    plot_array : One frame.

    Examples
    --------
    >>> import condperc as cp
    >>> from condperc import plotting
    >>> run = cp.simulate_etch(cp.preset("paper", rows=5, cols=5, t_max=3), rng=4, times=[1.0, 2.0, 3.0])
    >>> import pathlib, tempfile
    >>> written = plotting.save_movie(run, pathlib.Path(tempfile.mkdtemp()) / "etch.gif")
    >>> written["gif"].suffix
    '.gif'
    """
    import matplotlib.animation as animation  # lazy: matplotlib loads with the first figure

    r, index = as_run(data, run)
    if times is None:
        times = np.asarray(r.times, dtype=float)
        if draft_figures() and times.size > DRAFT_FRAMES:
            pick = np.linspace(0, times.size - 1, DRAFT_FRAMES).round().astype(int)
            times = times[np.unique(pick)]
    times = np.asarray(times, dtype=float)
    g = _run_conductance(data, r, index, times)
    width_px = max(int(width_px), 800)
    path = Path(path)
    with style():
        fig = new_figure(2.0, 0.95)
        dpi = DRAFT_DPI if draft_figures() else width_px / fig.get_figwidth()
        left, right = fig.subplots(1, 2, width_ratios=[1.0, 1.1])
        right.plot(times, g, "-", color=OKABE_ITO["blue"], lw=1.4, marker="o", ms=2.5)
        right.set_xlim(times.min(), times.max())
        right.set_xlabel(time_label(r.params))
        if np.any(g > 0):
            unit = si_axis(right.yaxis, "S", g)
            right.set_ylim(0, float(g.max()) * 1.1)
        else:
            unit = "S"
            right.set_ylim(-0.05, 1)
            right.set_yticks([0])
            note(right, f"this run does not conduct by t = {times.max():g}")
        right.set_ylabel(f"conductance G ({unit})")
        who = f"run {index}" if index is not None else "this run"
        right.set_title(f"G(t) of {who}")
        cursor = right.axvline(times[0], color=OKABE_ITO["vermillion"], lw=1)
        (dot,) = right.plot([times[0]], [g[0]], "o", color=OKABE_ITO["vermillion"], ms=5)

        def frame(k):
            left.clear()
            plot_array(r, times[k], ax=left, run=index, legend=False)
            cursor.set_xdata([times[k], times[k]])
            dot.set_data([times[k]], [g[k]])
            return ()

        # laid out once, on the last frame (the most clusters), and then held: every
        # frame has its panels in the same place, and none pays for the layout again
        frame(len(times) - 1)
        fig.draw_without_rendering()
        fig.set_layout_engine("none")
        anim = animation.FuncAnimation(fig, frame, frames=len(times), blit=False)
        out = {}
        with atomic_path(path) as tmp:
            anim.save(str(tmp), writer=animation.PillowWriter(fps=fps), dpi=dpi)
        out["gif"] = path
        if mp4:
            if animation.writers.is_available("ffmpeg"):
                mp4_path = path.with_suffix(".mp4")
                with atomic_path(mp4_path) as tmp:
                    # yuv420p and even sizes: what every player decodes
                    anim.save(str(tmp), writer=animation.FFMpegWriter(
                        fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p",
                                                              "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"]),
                        dpi=dpi)
                out["mp4"] = mp4_path
            else:
                out["note"] = "ffmpeg is not installed: the movie is written as a GIF only"
    return out
