"""The ensemble's seeding, importable from here too (it lives in :mod:`condperc._seeds`)."""

from .._seeds import circuit_seed, root_seed_sequence, run_seeds

__all__ = ["circuit_seed", "root_seed_sequence", "run_seeds"]
