"""Deprecations: an old public name or call form keeps working for one release and warns.

Every deprecation goes through :func:`warn_deprecated`, so the message,
the category (:class:`DeprecationWarning`) and where the warning points
(the caller's line) are the same everywhere; see ``docs/api-conventions.md``.
"""

from __future__ import annotations

import functools
import inspect
import warnings

__all__ = ["DEPRECATED_SINCE", "REMOVED_IN", "TupleCompat", "keyword_only", "warn_deprecated"]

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


def keyword_only(*names: str):
    """Decorator: the options ``names``, once positional, are keyword-only now.

    The function is written with them after ``*``; a call that still gives
    them by position works, with a warning, for one release.
    """
    def decorate(func):
        positional = sum(1 for p in inspect.signature(func).parameters.values()
                         if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD))

        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            if len(args) > positional:
                extra = args[positional:]
                if len(extra) > len(names):
                    raise TypeError(f"{func.__name__}() takes {positional} positional "
                                    f"arguments but {len(args)} were given")
                given = names[:len(extra)]
                warn_deprecated(f"{func.__name__}() with {', '.join(given)} by position",
                                f"{func.__name__}(..., {given[0]}=...)")
                kwargs.update(zip(given, extra, strict=True))
                args = args[:positional]
            return func(*args, **kwargs)

        return wrapper

    return decorate


class TupleCompat:
    """Mixin of a result that a function used to return as a tuple.

    Unpacking or indexing the result as that tuple still works for one
    release and warns.  A class sets ``_tuple_fields`` (the attributes, in
    the old tuple's order) and ``_tuple_origin`` (the call that returned it,
    e.g. ``"tunnel_pairs()"``).
    """

    _tuple_fields: tuple = ()
    _tuple_origin = ""

    def _old_tuple(self, verb: str) -> tuple:
        names = self._tuple_fields
        warn_deprecated(f"{verb} {self._tuple_origin} as ({', '.join(names)})",
                        "its " + " and ".join(f".{n}" for n in names), stacklevel=4)
        return tuple(getattr(self, n) for n in names)

    def __iter__(self):
        return iter(self._old_tuple("unpacking"))

    def __getitem__(self, index):
        return self._old_tuple("indexing")[index]
