"""Parameter sweeps: one experiment per point of a grid, on the same engine."""

from __future__ import annotations

import contextlib
import fnmatch
import itertools
import json
import os
import re
from pathlib import Path

from .._errors import CondpercError, InputFileError, ParameterError
from .._io import (
    LOCK_NAME,
    TEMPORARY_GLOB,
    FolderLock,
    atomic_path,
    atomic_write_text,
    make_folder,
    refuse_links,
)
from .._params import Params, preset
from .._record import check_times
from .._seeds import root_seed_sequence
from ._budget import check_budget
from ._engine import run_experiment
from ._output import options_identity

__all__ = ["point_params", "run_sweep", "sweep_points"]


def point_params(base: Params | str, changes: dict) -> Params:
    """The parameters of one point: ``base`` with ``changes``, as ``condperc run`` builds them.

    Parameters
    ----------
    base : Params or str
        A preset name (``"paper"``, ``"gold"``): the point is
        ``preset(base, **changes)``, so a ``material`` takes that metal's
        constants and the gold preset re-matches ``v0`` to the changed
        geometry, exactly as ``condperc run --preset base --set ...``.  A
        :class:`Params` (a ``--config`` file): the point is
        ``base.replace(**changes)``, as ``condperc run --config``.
    changes : dict
        Field names to values (strings with units allowed).

    Raises
    ------
    ParameterError
        For a bad value, or a ``material`` change on a :class:`Params`
        base (which would change the label and none of the constants).
    """
    if isinstance(base, str):
        return preset(base, **changes)
    if "material" in changes:
        raise ParameterError("material: changing it on a parameter file would change only the "
                             "label; start from a preset name (base='gold') and put material in the grid")
    return base.replace(**changes) if changes else base


def sweep_points(base: Params | str, grid: dict[str, list]) -> list[tuple[dict, Params]]:
    """Every combination of the grid's values, validated before anything runs.

    ``base`` is a preset name or a :class:`Params` (see :func:`point_params`).
    Returns ``(changes, params)`` pairs in the order of
    :func:`itertools.product` over the keys as given.

    Parameters
    ----------
    base : str or Params
        A preset name or a :class:`Params`.
    grid : dict of str to list
        The values of each swept parameter.

    Returns
    -------
    list of (dict, Params)
        Each point's changes and its parameters.

    Raises
    ------
    ParameterError
        For an empty grid, an unknown key or a bad value.

    See Also
    --------
    run_sweep : Runs an experiment at each point.

    Examples
    --------
    >>> from condperc.experiment import sweep_points
    >>> points = sweep_points("paper", {"rows": [4, 6], "length_spread": [0.1]})
    >>> [(c, p.rows) for c, p in points]
    [({'rows': 4, 'length_spread': 0.1}, 4), ({'rows': 6, 'length_spread': 0.1}, 6)]
    """
    if not grid:
        raise ParameterError("grid: give at least one parameter with its values")
    for key, values in grid.items():
        if not values:
            raise ParameterError(f"{key}: the sweep needs at least one value")
    points = []
    for combo in itertools.product(*grid.values()):
        changes = dict(zip(grid, combo, strict=True))
        points.append((changes, point_params(base, changes)))
    return points


def _folder_name(index: int, changes: dict) -> str:
    text = "_".join(f"{k}={v}" for k, v in changes.items())
    text = re.sub(r"[^A-Za-z0-9._=+-]+", "", text.replace(" ", ""))
    return f"point-{index:03d}_{text}"[:120]


SWEEP_MANIFEST = "sweep.json"


def _check_sweep_folder(out: Path, identity: dict, folders: list[str], *,
                        locked: bool = False) -> bool:
    """Whether ``out`` holds this sweep already; refuse anything but it or a new folder.

    A non-empty folder without :data:`SWEEP_MANIFEST` holds someone else's
    files (its ``sweep.csv`` would be replaced); one with a manifest of
    another sweep would get a table of other points.  Links are not
    followed (see :func:`condperc._io.refuse_links`).
    """
    try:
        if out.exists() and not out.is_dir():
            raise InputFileError(f"{out}: exists and is not a folder")
        if not out.is_dir():
            return False
        if not locked:
            FolderLock(out).probe()  # a folder in use: say so, whatever it holds
        refuse_links(out, [SWEEP_MANIFEST, "sweep.csv", *folders])
        manifest = out / SWEEP_MANIFEST
        if manifest.exists():
            try:
                old = json.loads(manifest.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise InputFileError(f"{manifest}: unreadable sweep manifest "
                                     f"({' '.join(str(exc).split())})") from None
            if not isinstance(old, dict) or old.get("identity") != identity:
                raise CondpercError(f"{out}: holds a sweep with other settings; "
                                    "choose another output folder")
            return True
        if any(p.name != LOCK_NAME and not fnmatch.fnmatch(p.name, TEMPORARY_GLOB)
               for p in out.iterdir()):
            raise CondpercError(f"{out}: is not empty and is not a condperc sweep folder "
                                f"(no {SWEEP_MANIFEST}); choose another output folder")
    except OSError as exc:
        raise InputFileError(f"{out}: cannot read the output folder "
                             f"({exc.strerror or exc})") from None
    return False


def _sweep_identity(base, grid, rng, backend, mechanics_options=None) -> dict:
    root = root_seed_sequence(rng)
    return dict(base=base if isinstance(base, str) else base.to_dict(),
                grid={k: [str(v) for v in vals] for k, vals in grid.items()},
                seed=str(root.entropy), spawn_key=list(root.spawn_key), backend=backend,
                **options_identity(mechanics_options))


def run_sweep(base: Params | str, grid: dict[str, list], *, runs: int, rng=1,
              out: str | os.PathLike, workers=None, client=None, backend="kirchhoff",
              progress: bool = False, figures: bool = False, force: bool = False,
              max_memory: float | None = None, mechanics_options=None):
    """Run one experiment per grid point; return the combined summary table.

    ``base`` is a preset name or a :class:`Params`; each point is built by
    :func:`point_params`, as ``condperc run`` would build it.

    Every point uses the same root seed (common random numbers), so that
    differences between points are not blurred by different random draws.
    Each point's folder is a complete experiment folder (and resumes like
    one); ``out/sweep.csv`` holds all their summaries, one row per point and
    etch time, with a column per swept key; ``out/sweep.json`` marks the
    folder as this sweep's (a folder with other files, or of another
    sweep, is refused).  ``force``, ``max_memory``: as for :func:`run_experiment`.

    Parameters
    ----------
    base : str or Params
        A preset name or a :class:`Params`.
    grid : dict of str to list
        The values of each swept parameter.
    runs : int
        Runs per point.
    rng : int, SeedSequence or Generator
        The root seed of every point.
    out : path
        The sweep's folder.
    workers, client, backend, progress, figures, force, max_memory, mechanics_options
        As for :func:`run_experiment`.

    Returns
    -------
    pandas.DataFrame
        Every point's summary, one row per point and etch time.

    Raises
    ------
    ParameterError
        For a bad grid or point, or an experiment above the limits.
    CondpercError
        If ``out`` holds something else.

    See Also
    --------
    sweep_points : The points.
    run_experiment : One point.

    Examples
    --------
    >>> import tempfile
    >>> import condperc as cp
    >>> from condperc.experiment import run_sweep
    >>> table = run_sweep(cp.preset("paper", t_max=2), {"rows": [3, 4]}, runs=1, rng=1,
    ...                   out=tempfile.mkdtemp())
    >>> table[["rows", "t", "p_span"]].to_numpy().tolist()
    [[3.0, 1.0, 0.0], [3.0, 2.0, 0.0], [4.0, 1.0, 0.0], [4.0, 2.0, 0.0]]
    """
    points = sweep_points(base, grid)
    out = Path(out)
    folders = [_folder_name(index, changes) for index, (changes, _) in enumerate(points)]
    identity = _sweep_identity(base, grid, rng, backend, mechanics_options)
    for _, params in points:  # every point within the limits, before anything is written
        check_budget(params, int(runs), len(check_times(None, params)), workers,
                     max_memory=max_memory)
    _check_sweep_folder(out, identity, folders)  # refuse before creating anything
    make_folder(out)
    with FolderLock(out):  # one process per sweep folder, for the whole sweep
        if not _check_sweep_folder(out, identity, folders, locked=True):
            atomic_write_text(out / SWEEP_MANIFEST, json.dumps(dict(identity=identity), indent=1))
        for tmp in out.glob(TEMPORARY_GLOB):  # under the lock: left by a process that ended
            with contextlib.suppress(OSError):
                tmp.unlink()
        table = _run_points(points, folders, out, runs=runs, rng=rng, backend=backend,
                            workers=workers, client=client, progress=progress,
                            figures=figures, force=force, max_memory=max_memory,
                            mechanics_options=mechanics_options)
        with atomic_path(out / "sweep.csv") as tmp:
            table.to_csv(tmp, index=False, float_format="%.10g")
    return table


def _run_points(points, folders, out, **kw):
    import pandas as pd  # lazy: keeps `import condperc` fast

    frames = []
    for (changes, params), folder in zip(points, folders, strict=True):
        result = run_experiment(params, out=out / folder, **kw)
        frame = result.summary.copy()
        for pos, (key, value) in enumerate(changes.items()):
            frame.insert(pos, key, getattr(params, key))
            frame.insert(pos + 1, f"{key}_given", str(value))
        frame.insert(0, "point", len(frames))
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)
