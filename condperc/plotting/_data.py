"""What the plot functions accept: result objects, or the folders they were saved in."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from .._errors import CondpercError, InputFileError

__all__ = ["as_result", "as_run", "load_result"]


def load_result(folder: str | os.PathLike):
    """An :class:`~condperc.ExperimentResult` read back from an output folder of ``condperc run``.

    Reads ``manifest.json``, ``params.toml``, ``summary.csv``, ``runs.nc``
    and, when present, run 0's contacts (``example_run``).

    Raises
    ------
    InputFileError
        If the folder is not a complete condperc result folder.
    """
    import pandas as pd
    import xarray as xr

    from .._params import load_params
    from ..experiment import ExperimentResult

    folder = Path(folder)
    if not folder.is_dir():
        raise InputFileError(f"{folder}: no such result folder")
    need = [folder / n for n in ("manifest.json", "params.toml", "summary.csv", "runs.nc")]
    missing = [p.name for p in need if not p.is_file()]
    if missing:
        raise InputFileError(f"{folder}: not a finished condperc result folder (no "
                             f"{', '.join(missing)})")
    try:
        info = json.loads(need[0].read_text(encoding="utf-8"))["identity"]
        summary = pd.read_csv(need[2])
        with xr.open_dataset(need[3]) as ds:
            dataset = ds.load()
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputFileError(f"{folder}: cannot read the result ({exc})") from None
    params = load_params(need[1])
    run = None
    first = folder / "contacts" / "run-00000.npz"
    if first.is_file():
        from ..mechanics import load_run

        run = load_run(first)
    return ExperimentResult(params=params, seed=int(info["seed"]),
                            times=np.asarray(info["times"], dtype=float), dataset=dataset,
                            summary=summary, timings={}, out=folder, example_run=run)


def as_result(data):
    """``data`` as an ExperimentResult: one already, or a result folder."""
    if isinstance(data, (str, os.PathLike)):
        return load_result(data)
    if hasattr(data, "summary") and hasattr(data, "dataset"):
        return data
    raise CondpercError("data: expected an ExperimentResult or the folder of one, got "
                        f"{type(data).__name__}")


def as_run(data, run: int | None = None):
    """``(EtchRun, index)`` from an EtchRun, an ExperimentResult or a result folder.

    ``run`` selects the run of an experiment (default 0); for an EtchRun it
    is only the index to name in titles (None: unnamed).
    """
    if hasattr(data, "tip_positions"):
        return data, run
    run = 0 if run is None else int(run)
    if isinstance(data, (str, os.PathLike)):
        folder = Path(data)
        if folder.suffix == ".npz":
            from ..mechanics import load_run

            return load_run(folder), None
        path = folder / "contacts" / f"run-{run:05d}.npz"
        if not path.is_file():
            raise InputFileError(f"{folder}: has no run {run} (no {path.name})")
        from ..mechanics import load_run

        return load_run(path), run
    if hasattr(data, "example_run"):
        if data.example_run is None:
            raise CondpercError("data: this ExperimentResult keeps no example run")
        if run != 0 and data.out is not None:
            return as_run(data.out, run)
        return data.example_run, 0
    raise CondpercError("data: expected an EtchRun, an ExperimentResult or a result folder, "
                        f"got {type(data).__name__}")
