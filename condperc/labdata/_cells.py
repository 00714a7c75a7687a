"""The cells of a lab file: numbers, timestamps, instrument markers, units, SI values.

A cell is a number (a decimal comma allowed where commas do not separate
fields), a clock timestamp, a missing value, or an instrument's marker of
an overflow or of no reading.  :func:`_to_si` turns the parsed columns into
SI, from the units the header gives, the options, or an assumption that it
reports.
"""

from __future__ import annotations

import math
import re
from datetime import datetime, timedelta

import numpy as np

from .._errors import InputFileError, ParameterError
from ._curve import _factor

# Kinds of cell: a value, a missing value (empty, NaN), an instrument marker.
_OK, _MISSING_KIND, _MARKER = 0, 1, 2

#: Magnitude from which a reading is an instrument's marker, not a value:
#: Keithley source meters write +9.9E37 for an overflow and 9.91E37 for
#: "no reading" (NaN); nothing measured in a lab comes near 1e37 in SI.
OVERFLOW_MARKERS = 9.9e37

#: Text cells that mark an overflow or a missing reading (lower case).
_MARKER_TEXT = {"overflow", "+overflow", "-overflow", "ovfl", "ovrflw", "over", "ol", "+ol",
                "-ol", "inf", "+inf", "-inf", "infinity", "+infinity", "-infinity"}

#: ``time_unit`` values meaning Excel (and LibreOffice) serial day numbers:
#: days since 1899-12-30, the fraction being the time of day.
EXCEL_DAYS = ("excel", "excel days", "excel-days", "excel_days", "serial days")

# "name (unit)", "name [unit]", or "name / unit" (the IUPAC quantity-calculus form)
_UNIT_RE = re.compile(r"^(?P<name>.*?)\s*(?:[(\[]\s*(?P<u1>[^)\]]*?)\s*[)\]]|/\s*(?P<u2>\S+))\s*$")

_MISSING = {"", "nan", "-nan", "+nan", "na", "n/a", "none", "null"}

# A decimal comma in a field separated by semicolons, tabs or spaces: "1,5e-9"
_DECIMAL_COMMA = re.compile(r"^[+-]?(\d+,\d*|,\d+)([eE][+-]?\d+)?$")

# Clock timestamps: ISO 8601 and "YYYY-mm-dd HH:MM:SS[.f]" (also with "/")
_STAMP = re.compile(r"^\d{4}[-/]\d{2}[-/]\d{2}(?:[T ]\d{1,2}:\d{2}(?::\d{2}(?:[.,]\d+)?)?)?"
                    r"(?:Z|[+-]\d{2}:?\d{2})?$")

_SI = {"time": "s", "current": "A", "voltage": "V"}


def _split_name_unit(header: str) -> tuple[str, str | None]:
    """``"time (min)"`` -> ``("time", "min")``; ``"Current"`` -> ``("Current", None)``."""
    m = _UNIT_RE.match(header.strip())
    if m and m.group("name"):
        unit = m.group("u1") if m.group("u1") is not None else m.group("u2")
        return m.group("name").strip(), unit.strip()
    return header.strip(), None


def _normal(name: str) -> str:
    return " ".join(name.lower().replace("-", " ").split())


def _number(cell: str, delim: str | None) -> float | None:
    """The cell as a float (a decimal comma allowed unless commas separate fields)."""
    try:
        return float(cell)
    except ValueError:
        pass
    if delim != "," and _DECIMAL_COMMA.match(cell.strip()):
        return float(cell.replace(",", "."))
    return None


def _timestamp(cell: str) -> datetime | None:
    """The cell as a clock timestamp (ISO 8601, "YYYY-mm-dd HH:MM:SS[.f]"), else None."""
    s = cell.strip()
    if not _STAMP.match(s):
        return None
    s = s[:10].replace("/", "-") + s[10:]
    try:
        return datetime.fromisoformat(s.replace(",", "."))
    except ValueError:
        return None


def _is_datum(cell: str, delim: str | None = None) -> bool:
    """A number, a timestamp, a missing value or an instrument marker: data, not a name."""
    c = cell.strip().lower()
    return (_number(cell, delim) is not None or c in _MISSING or c in _MARKER_TEXT
            or _timestamp(cell) is not None)


def _option(names: dict, key: str, value=None) -> str:
    """How an option is named in a message: ``current_col=7`` or ``--current-col 7``."""
    flag = names[key]
    if value is None:
        return flag
    return f"{flag} {value}" if flag.startswith("-") else f"{flag}={value!r}"


def _unit_option(unit, key: str, names: dict) -> str | None:
    """A unit option, checked before the file is read (``excel`` allowed for the time)."""
    if unit is None:
        return None
    role = key.split("_")[0]
    example = {"time": "min", "current": "nA", "voltage": "mV"}[role]
    option = _option(names, key)
    if not isinstance(unit, str) or not unit.strip():
        raise ParameterError(f"{option}: expected a unit such as {example}, got {unit!r}")
    unit = unit.strip()
    if not (role == "time" and unit.lower() in EXCEL_DAYS):
        _unit_factor(unit, _SI[role], option)
    return unit


def _unit_factor(unit: str, si: str, option: str) -> float:
    """Multiplier from a unit given as an option to ``si``, or ParameterError naming it."""
    try:
        return _factor(unit, si, option, option)
    except InputFileError:
        what = {"s": "time", "A": "current", "V": "voltage"}[si]
        raise ParameterError(f"{option}: {unit!r} is not a {what} unit pint knows (expected "
                             f"a unit like {si})") from None


def _stamp_seconds(stamps: list, time: np.ndarray, where: str) -> tuple[np.ndarray, str]:
    """Seconds from the earliest timestamp (NaN where a row has none), and that timestamp."""
    present = [s for s in stamps if s is not None]
    aware = {s.tzinfo is not None for s in present}
    if len(aware) > 1:
        raise InputFileError(f"{where}: the time column mixes timestamps with and without a "
                             "time zone")
    origin = min(present)
    micro = timedelta(microseconds=1)
    out = np.array(time, dtype=float)
    for row, s in enumerate(stamps):
        out[row] = math.nan if s is None else ((s - origin) // micro) / 1e6
    return out, origin.isoformat(sep=" ")


def _to_si(raw: dict, headers, cols: dict, units: dict, given: dict, where: str, names: dict):
    """The columns in SI; the units recorded; notes; what was assumed (for the warning)."""
    values: dict[str, np.ndarray] = {}
    recorded: dict[str, str] = {}
    notes: list[str] = []
    assumed: list[str] = []
    for role, k in cols.items():
        si = _SI[role]
        written, option = units[role], _option(names, f"{role}_unit")
        wanted = given[role]
        x = raw[role]
        if role == "time" and raw["stamps"] is not None:
            if wanted is not None:
                raise InputFileError(f"{where}: column {headers[k]!r} holds timestamps; "
                                     f"{option} does not apply to it")
            values[role], origin = _stamp_seconds(raw["stamps"], x, where)
            recorded[role] = "s"
            notes.append(f"time: timestamps in column {headers[k]!r}, read as seconds from "
                         f"the earliest, {origin}")
            continue
        excel = role == "time" and (wanted or "").lower() in EXCEL_DAYS
        if excel or (role == "time" and wanted is None and written is None
                     and _looks_like_excel(headers[k], x)):
            if written is not None and _factor(written, "s", headers[k], where) != 86400.0:
                raise InputFileError(f"{where}: column {headers[k]!r} has unit {written!r}, "
                                     f"but {option} says Excel serial days")
            finite = x[np.isfinite(x)]
            origin = float(finite.min()) if finite.size else 0.0
            # x - origin is exact for dates within a factor 2 of each other (Sterbenz)
            values[role] = (x - origin) * 86400.0
            recorded[role] = "s"
            text = (f"time: column {headers[k]!r} read as Excel serial days, in seconds from "
                    f"the earliest ({_excel_date(origin)})")
            notes.append(text)
            if not excel:
                assumed.append(f"{text}: it has no unit and holds Excel dates; give "
                               f"{option} if it is another unit")
            continue
        if wanted is not None:
            factor = _unit_factor(wanted, si, option)
            if written is not None and not math.isclose(
                    _factor(written, si, headers[k], where), factor, rel_tol=1e-12):
                raise InputFileError(f"{where}: column {headers[k]!r} gives the unit "
                                     f"{written!r}, which {option} {wanted!r} contradicts")
            unit = wanted if written is None else written
        elif written is not None:
            factor, unit = _factor(written, si, headers[k], where), written
        else:
            factor, unit = 1.0, si
            text = f"{role}: no unit in column {headers[k]!r}, assuming {si}; give {option}"
            notes.append(text)
            assumed.append(text)
        values[role] = x * factor
        recorded[role] = unit
    return values, recorded, notes, assumed


def _looks_like_excel(header: str, x: np.ndarray) -> bool:
    """A column named like a date whose values are Excel serial days of 1970-2100."""
    if "date" not in _normal(_split_name_unit(header)[0]):
        return False
    finite = x[np.isfinite(x)]
    return bool(finite.size and np.all((finite > 25569) & (finite < 73051)))


def _excel_date(days: float) -> str:
    """An Excel serial day number as a date and time (days since 1899-12-30)."""
    try:
        return (datetime(1899, 12, 30) + timedelta(days=days)).isoformat(sep=" ",
                                                                         timespec="seconds")
    except OverflowError:
        return f"serial day {days:g}"
