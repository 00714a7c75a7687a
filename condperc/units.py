"""Units at the edges: parsing quantities into SI and formatting them back.

condperc computes in SI throughout.  Strings with units (``"20 nm"``,
``"78 GPa"``, ``"2.5e-19 J"``) are parsed with pint only where values enter
(presets, TOML files, the command line) and formatted only where they leave
(tables, plots).
"""

from __future__ import annotations

import functools
import math
import numbers

from ._deprecation import keyword_only
from ._errors import ParameterError

__all__ = ["format_si", "registry", "to_si"]


@functools.lru_cache(maxsize=1)
def registry():
    """The pint ``UnitRegistry`` condperc uses (created once, on first use)."""
    import pint  # lazy: pint takes 0.5 s to import

    return pint.UnitRegistry(autoconvert_offset_to_baseunit=True)


def to_si(value, unit: str, *, name: str) -> float:
    """Convert ``value`` to a float in the SI unit ``unit``.

    Parameters
    ----------
    value : float, int or str
        A number (taken to be in SI already) or a string that pint parses,
        such as ``"20 nm"``.  A bare number in a string is taken as SI.
    unit : str
        The SI unit the result is expressed in, e.g. ``"m"``, ``"Pa"``,
        ``"J"``, ``"ohm"``, or ``""`` for a dimensionless quantity.
    name : str
        The parameter's name, used in error messages.

    Raises
    ------
    ParameterError
        If the string does not parse, or its unit has the wrong dimension.

    Returns
    -------
    float
        The value in ``unit``.

    See Also
    --------
    format_si : The other way, for display.
    condperc.preset : Accepts such strings for every field.

    Examples
    --------
    >>> from condperc.units import to_si
    >>> to_si("25 nm", "m", name="radius"), to_si(3e-8, "m", name="radius")
    (2.5e-08, 3e-08)
    """
    if isinstance(value, bool):
        raise ParameterError(f"{name}: expected a number, got {value!r}")
    if isinstance(value, numbers.Real):
        return float(value)
    if not isinstance(value, str):
        raise ParameterError(f"{name}: expected a number or a string with units, got {value!r}")
    text = value.strip()
    try:
        return float(text)
    except ValueError:
        pass
    ureg = registry()
    try:
        q = ureg.Quantity(text)
    except Exception as exc:  # pint raises anything on garbage input
        # (AssertionError on ':', TypeError, tokenize errors...): all mean "not a quantity".
        raise ParameterError(
            f"{name}: cannot parse {value!r} as a quantity ({' '.join(str(exc).split())})"
        ) from None
    target = ureg.Quantity(1, unit or "dimensionless")
    if not isinstance(q, ureg.Quantity):
        q = ureg.Quantity(q, "dimensionless")
    if q.dimensionality != target.dimensionality:
        want = unit or "dimensionless"
        raise ParameterError(
            f"{name}: {value!r} has the wrong dimension, expected a quantity in {want}"
        )
    mag = q.to(target.units).magnitude
    try:
        mag = float(mag)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}: {value!r} is not a single real number") from None
    # Unit conversion multiplies by a power of ten and can leave a last-bit
    # artefact ("25 nm" -> 2.5000000000000002e-08); what the user wrote has
    # far fewer than 15 significant digits, so round those artefacts away.
    return float(f"{mag:.15g}")


_PREFIXES = ((1e12, "T"), (1e9, "G"), (1e6, "M"), (1e3, "k"), (1.0, ""), (1e-3, "m"),
             (1e-6, "µ"), (1e-9, "n"), (1e-12, "p"), (1e-15, "f"), (1e-18, "a"))


@keyword_only("digits")
def format_si(value: float, unit: str, *, digits: int = 4) -> str:
    """Format ``value`` (in SI ``unit``) with an engineering prefix, e.g. ``4.42 pN``.

    Parameters
    ----------
    value : float
        The value, in SI.
    unit : str
        Its SI unit (``""``: no prefix).
    digits : int, optional
        Significant digits.

    Returns
    -------
    str
        Such as ``"4.42 pN"``.

    Raises
    ------
    TypeError
        If ``value`` is not a number.

    See Also
    --------
    to_si : The other way.

    Examples
    --------
    >>> from condperc.units import format_si
    >>> format_si(4.42e-12, "N", digits=3), format_si(0.0, "S")
    ('4.42 pN', '0 S')
    """
    if value == 0 or not math.isfinite(value) or not unit:
        return f"{value:.{digits}g} {unit}".strip()
    a = abs(value)
    scale, prefix = next(((s, p) for s, p in _PREFIXES if a >= s * 0.9995), _PREFIXES[-1])
    return f"{value / scale:.{digits}g} {prefix}{unit}"
