"""Load the compiled (numba) kernels of the circuit solver when condperc is imported.

numba compiles each kernel once and caches it on disk (``cache=True``), but
every new process still pays for loading the cache: about 1 s for the first
kernel (numba's code generator starts) and 10-20 ms for each further one,
measured on the 2-core test machine.  Paid at import, a process's first
:func:`condperc.circuit.solve` costs what every later one does.  Set
``CONDPERC_JIT_WARMUP=0`` to skip it (e.g. for a command that never solves).
"""

from __future__ import annotations

import os

import numpy as np

from ._dispatch import solve
from ._history_solve import _first_joining_contact
from ._network import ResistorNetwork

__all__ = ["warm_up"]


def warm_up() -> None:
    """Run every kernel of a Kirchhoff solve once, on a 5-node network."""
    if os.environ.get("CONDPERC_JIT_WARMUP", "1") == "0":
        return
    # a bridge with a dead end (4) and a parallel pair: merging, the block search,
    # series reduction, assembly, the potentials' recovery and the KCL check
    edges = [(0, 1), (0, 2), (1, 3), (2, 3), (1, 2), (1, 4), (0, 1)]
    solve(ResistorNetwork.from_edges(edges, 1.0, 0, 3))  # also imports the factorisation
    one = np.zeros(1, np.int64)
    _first_joining_contact(2, one, one + 1, one, one + 1, 0, 1)
