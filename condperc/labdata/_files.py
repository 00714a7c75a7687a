"""Atomic file writes for the outputs of a comparison: :mod:`condperc._io`."""

from .._io import atomic_path as atomic_output
from .._io import atomic_write_text as atomic_write

__all__ = ["atomic_output", "atomic_write"]
