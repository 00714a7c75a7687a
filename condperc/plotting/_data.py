"""What the plot functions accept: result objects, or the folders they were saved in."""

from __future__ import annotations

import os
from pathlib import Path

from .._errors import CondpercError, InputFileError
from .._record import load_result
from ..mechanics import load_run

__all__ = ["as_result", "as_run", "load_result"]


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
            return load_run(folder), None
        path = folder / "contacts" / f"run-{run:05d}.npz"
        if not path.is_file():
            raise InputFileError(f"{folder}: has no run {run} (no {path.name})")
        return load_run(path), run
    if hasattr(data, "example_run"):
        if data.example_run is None:
            raise CondpercError("data: this ExperimentResult keeps no example run")
        if run != 0 and data.out is not None:
            return as_run(data.out, run)
        return data.example_run, 0
    raise CondpercError("data: expected an EtchRun, an ExperimentResult or a result folder, "
                        f"got {type(data).__name__}")
