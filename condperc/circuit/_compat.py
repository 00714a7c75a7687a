"""Deprecation warnings of the circuit API, one message format for all."""

from __future__ import annotations

import warnings

__all__ = ["warn_deprecated"]


def warn_deprecated(old: str, new: str, *, stacklevel: int = 3) -> None:
    """Warn that ``old`` is deprecated in favour of ``new``.

    A :class:`DeprecationWarning` pointing at the caller's caller (the
    user's line), which Python's default filter shows once per calling line.
    """
    warnings.warn(f"{old} is deprecated since condperc 0.2 and will be removed in 0.3; "
                  f"use {new}", DeprecationWarning, stacklevel=stacklevel)
