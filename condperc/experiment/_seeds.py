"""Seeding of ensembles: run k depends only on the parameters, the seed and k."""

from __future__ import annotations

import numbers

import numpy as np

from .._errors import ParameterError

__all__ = ["circuit_seed", "root_seed_sequence", "run_seeds"]


def root_seed_sequence(rng) -> np.random.SeedSequence:
    """The root :class:`numpy.random.SeedSequence` of an ensemble.

    ``rng`` may be None (fresh entropy, recorded so the ensemble can be
    re-run), a non-negative integer, or a ``SeedSequence``.  A ``Generator``
    is refused: its state cannot be written to a file, so an ensemble seeded
    with it could not be reproduced or resumed.
    """
    if rng is None:
        return np.random.SeedSequence()
    if isinstance(rng, np.random.SeedSequence):
        return rng
    if isinstance(rng, numbers.Integral) and not isinstance(rng, bool):
        if rng < 0:
            raise ParameterError(f"rng: the seed must be a non-negative integer, got {rng}")
        return np.random.SeedSequence(int(rng))
    raise ParameterError(
        f"rng: an ensemble needs an integer seed or a SeedSequence, got {type(rng).__name__}"
    )


def run_seeds(root: np.random.SeedSequence, runs: int) -> list[np.random.SeedSequence]:
    """``root.spawn(runs)`` without advancing ``root`` (so it can be called again)."""
    return [np.random.SeedSequence(root.entropy, spawn_key=(*root.spawn_key, k),
                                   pool_size=root.pool_size) for k in range(runs)]


def circuit_seed(run_seed: np.random.SeedSequence) -> np.random.SeedSequence:
    """Seed of a run's contact-resistance draws, independent of its mechanics stream.

    The mechanics draws from ``default_rng(run_seed)``; the circuit from this
    child, so changing the resistance model never changes the clumping.
    """
    return np.random.SeedSequence(run_seed.entropy, spawn_key=(*run_seed.spawn_key, 0),
                                  pool_size=run_seed.pool_size)
