"""Compile the mechanics' numba kernels into numba's on-disk cache, ahead of the first etch.

numba compiles a kernel the first time it is called and caches the machine
code beside its source (``cache=True``); a later process only loads it.
The mechanics have about fifty kernels, and compiling them costs about 45 s
of CPU, paid by the first etch of a fresh installation (and, in the test
suite, by each of its worker processes that gets there before the cache
is written).  ``make`` runs this module once after installing condperc::

    python -m condperc.mechanics._warmup

It etches small arrays through every path that has kernels of its own:
both contact models, the three boundaries, the elastica, contact friction,
the lattice neighbours, and the per-wire adjacency and cut-out regions of
large arrays (forced on a small one by :class:`MechanicsOptions`), then
takes the cluster statistics of a history.  Nothing is written but the
cache; running it again costs a few seconds.
"""

from __future__ import annotations

import time

from .. import percolation
from .._params import Params, preset
from ._options import MechanicsOptions
from ._run import simulate_etch

__all__ = ["compile_kernels"]

#: The large-array paths, taken from the first wire on.
_LARGE = MechanicsOptions(member_lists_min=0, adjacency_min=0, extract_min=0)

#: The choices of :class:`~condperc.Params` that take mechanics paths of their own.
MECHANICS_CHOICES = ("contact_model", "boundary", "bending", "neighbours")


def etches() -> list[tuple[Params, MechanicsOptions | None]]:
    """The small etches (parameters, solver options) that reach every kernel."""
    base = preset("paper", rows=6, cols=6, t_max=6.0)
    variants = [{}, {"bending": "elastica"}, {"neighbours": "lattice"}]
    out = []
    for model in ("sliding", "welded"):
        for boundary in ("rigid", "free", "periodic"):
            for extra in variants + ([{"contact_friction": 1.0}] if model == "sliding" else []):
                out.append((base.replace(contact_model=model, boundary=boundary, **extra), None))
        out.append((base.replace(contact_model=model, rows=8, cols=8), _LARGE))
    return out


def compile_kernels() -> float:
    """Run :func:`etches` and the cluster statistics of one; the CPU seconds it took."""
    start = time.process_time()
    for params, options in etches():
        run = simulate_etch(params, rng=0, options=options)
    percolation.history_stats(run, [2.0, 4.0, 6.0])
    return time.process_time() - start


if __name__ == "__main__":
    print(f"condperc: mechanics kernels compiled and cached ({compile_kernels():.0f} s of CPU)")
