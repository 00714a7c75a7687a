"""What an experiment will need, estimated before anything runs, and its limits.

The estimate (all figures from BENCHMARKS.md, 2-core Xeon, Python 3.11):

``BASE_BYTES``
    the interpreter with numpy, scipy, numba and networkx loaded (about
    190 MB measured as the peak RSS of a trivial run);
``BYTES_PER_WIRE``
    the etch's working set per wire: the 1000 x 1000 etch peaked at
    2.16 GB (``time -v``) with 13 snapshots, i.e. about 1.8 kB per wire
    beside the base and the snapshots;
``16 * n_times`` bytes per wire
    the tip snapshots (two doubles per wire and snapshot time);
``8 * STEP_ARRAYS`` bytes per etch step
    the per-step records of an etch;
``BYTES_PER_RUN + 8 * n_times * VALUES_PER_TIME`` bytes per run
    the ensemble's bookkeeping (seed objects, futures) and its results.

Each worker process holds one etch at a time, so the etch part counts
once per worker.  Work is counted in wire-steps (wires x etch steps x
runs): an etch step costs about 2.6e-5 s per wire (100 x 100: 68 s for
260 steps; 1000 x 1000: 2 h for 260 steps).

Limits: :data:`MAX_MEMORY` (``--max-memory``), :data:`MAX_STEPS` etch
steps per run (``t_max / dt``) and :data:`MAX_WIRE_STEPS` in all (about
300 CPU-days).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from .._errors import ParameterError

__all__ = ["MAX_MEMORY", "MAX_STEPS", "MAX_WIRE_STEPS", "Budget", "check_budget",
           "estimate", "format_bytes", "parse_bytes"]

BASE_BYTES = 200e6
BYTES_PER_WIRE = 1800.0
STEP_ARRAYS = 8
BYTES_PER_RUN = 500.0
VALUES_PER_TIME = 12
SECONDS_PER_WIRE_STEP = 2.6e-5

#: Default memory limit (bytes) of an experiment; raise it with ``--max-memory``.
MAX_MEMORY = 16 * 2**30
#: Largest number of etch steps (``t_max / dt``) of one run.
MAX_STEPS = 1_000_000
#: Largest total work, wires x etch steps x runs.
MAX_WIRE_STEPS = 1e12


@dataclass(frozen=True)
class Budget:
    """What an experiment needs.

    Attributes
    ----------
    memory : float
        Peak resident memory (bytes), estimated.
    steps : float
        Etch steps of one run, ``t_max / dt``.
    wire_steps : float
        Work: wires x steps x runs.
    """

    memory: float
    steps: float
    wire_steps: float

    @property
    def cpu_seconds(self) -> float:
        return self.wire_steps * SECONDS_PER_WIRE_STEP


def estimate(params, runs: int, n_times: int, workers: int | None = None) -> Budget:
    """The :class:`Budget` of ``runs`` etches of ``params`` with ``n_times`` snapshots."""
    wires = float(params.rows) * float(params.cols)
    steps = math.ceil(params.t_max / params.dt)
    per_etch = wires * (BYTES_PER_WIRE + 16.0 * n_times) + 8.0 * STEP_ARRAYS * steps
    parallel = max(1, min(int(workers or 1), int(runs)))
    memory = (BASE_BYTES * parallel + per_etch * parallel
              + float(runs) * (BYTES_PER_RUN + 8.0 * n_times * VALUES_PER_TIME))
    return Budget(memory, float(steps), wires * steps * float(runs))


def format_bytes(n: float) -> str:
    """``74.5 GiB``-style text for a number of bytes."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


_SIZE = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([KMGT]i?B?|B)?\s*$",
                   re.IGNORECASE)


def parse_bytes(text: str) -> float:
    """Bytes from ``"16 GiB"``, ``"500MB"``, ``"32G"`` (binary prefixes), or a plain number."""
    m = _SIZE.match(str(text))
    if not m:
        raise ParameterError(f"max_memory: expected a size such as 16GiB, got "
                             f"{str(text)[:40]!r}")
    value, unit = float(m.group(1)), (m.group(2) or "B").upper()
    power = "BKMGT".index(unit[0])
    size = value * (1024.0 if "I" in unit or len(unit) == 1 else 1000.0) ** power
    if not math.isfinite(size) or size <= 0:
        raise ParameterError(f"max_memory: must be positive, got {text!r}")
    return size


def check_budget(params, runs: int, n_times: int, workers: int | None = None, *,
                 max_memory: float | None = None) -> Budget:
    """Refuse, in one line with the estimate, an experiment above the limits.

    Raises
    ------
    ParameterError
        If the memory estimate exceeds ``max_memory`` (default
        :data:`MAX_MEMORY`), the steps of one run exceed :data:`MAX_STEPS`,
        or the work exceeds :data:`MAX_WIRE_STEPS`.
    """
    limit = MAX_MEMORY if max_memory is None else float(max_memory)
    b = estimate(params, runs, n_times, workers)
    if b.steps > MAX_STEPS:
        raise ParameterError(
            f"dt: t_max / dt = {b.steps:.3g} etch steps per run; limit {MAX_STEPS:.0e} "
            "(raise dt or lower t_max)")
    if b.memory > limit:
        raise ParameterError(
            f"the experiment needs ~{format_bytes(b.memory)} ({params.rows} x {params.cols} "
            f"wires, {b.steps:.3g} steps, {runs} runs); limit {format_bytes(limit)}; "
            "raise with max_memory=...")
    if b.wire_steps > MAX_WIRE_STEPS:
        raise ParameterError(
            f"the experiment is ~{b.wire_steps:.3g} wire-steps (~{b.cpu_seconds / 86400:.3g} "
            f"CPU-days); limit {MAX_WIRE_STEPS:.0e}: split it into smaller ensembles")
    return b
