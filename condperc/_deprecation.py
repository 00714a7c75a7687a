"""Deprecations: an old public name or call form keeps working for one release and warns.

Every deprecation goes through :func:`warn_deprecated`, so the message,
the category (:class:`DeprecationWarning`) and where the warning points
(the caller's line) are the same everywhere; see ``docs/api-conventions.md``.
"""

from __future__ import annotations

import warnings

__all__ = ["DEPRECATED_SINCE", "REMOVED_IN", "warn_deprecated"]

#: The release that deprecates the names of :doc:`api-conventions`' table of renames.
DEPRECATED_SINCE = "0.2"
#: The release that removes them.
REMOVED_IN = "0.3"


def warn_deprecated(old: str, new: str, *, stacklevel: int = 3) -> None:
    """Warn that ``old`` is deprecated in favour of ``new``.

    ``stacklevel`` 3 points at the caller of the function that calls this
    one, which is the line to change.
    """
    warnings.warn(f"{old} is deprecated since condperc {DEPRECATED_SINCE} and will be removed "
                  f"in {REMOVED_IN}; use {new}", DeprecationWarning, stacklevel=stacklevel)
