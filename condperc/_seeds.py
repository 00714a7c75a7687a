"""Seeding of ensembles: run k depends only on the parameters, the root seed and k."""

from __future__ import annotations

import numbers

import numpy as np

from ._errors import ParameterError

__all__ = ["as_seed_sequence", "circuit_seed", "root_seed_sequence", "run_seeds"]

#: Upper bound (exclusive) of the entropy drawn from a Generator given as ``rng``.
_ENTROPY_BOUND = 2**63


def as_seed_sequence(rng) -> np.random.SeedSequence:
    """``rng`` (SPEC 7: None, an int, a SeedSequence or a Generator) as a SeedSequence.

    None draws fresh entropy from the operating system; an integer is the
    entropy; a SeedSequence is used as given; a Generator is advanced by one
    draw, whose value becomes the entropy, so that the sequence (and with it
    an ensemble) is recorded by one integer and can be repeated from it.
    """
    if rng is None:
        return np.random.SeedSequence()
    if isinstance(rng, np.random.SeedSequence):
        return rng
    if isinstance(rng, np.random.Generator):
        return np.random.SeedSequence(int(rng.integers(_ENTROPY_BOUND, dtype=np.int64)))
    if isinstance(rng, numbers.Integral) and not isinstance(rng, bool):
        if rng < 0:
            raise ParameterError(f"rng: the seed must be a non-negative integer, got {rng}")
        return np.random.SeedSequence(int(rng))
    raise ParameterError("rng: expected None, a non-negative integer, a SeedSequence or a "
                         f"Generator, got {type(rng).__name__}")


def root_seed_sequence(rng) -> np.random.SeedSequence:
    """The root :class:`numpy.random.SeedSequence` of an ensemble (see :func:`as_seed_sequence`)."""
    return as_seed_sequence(rng)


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
