"""Reading a measured current-versus-time curve from a text file.

Source meters and lab scripts write I–t curves as CSV, TSV or
whitespace-separated columns, often after a preamble of comment or
metadata lines, with the units in the column names (``time (s)``,
``t [min]``, ``current (nA)``, ``I [uA]``, ``Current / A``).
:func:`read_curve` finds the time and current columns by name, converts
them to SI through pint, and returns a :class:`LabCurve`.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._errors import InputFileError, ParameterError

__all__ = ["CURRENT_NAMES", "MIN_POINTS", "TIME_NAMES", "LabCurve", "LabDataWarning",
           "read_curve"]

#: Fewest valid (finite, distinct-time) points a curve must have.  A fit has
#: three parameters; five points leave two degrees of freedom for the noise.
MIN_POINTS = 5

#: Column names (lower case, unit removed) taken to be the time column.
TIME_NAMES = ("time", "t", "relative time", "elapsed time", "elapsed", "timestamp",
              "time stamp", "etch time", "time_s", "seconds")
#: Column names (lower case, unit removed) taken to be the current column.
CURRENT_NAMES = ("current", "i", "curr", "measured current", "current reading", "imeas",
                 "i_meas", "smu current", "smua.measure.i", "smub.measure.i", "id")

_COMMENT_CHARS = ("#", "%", ";")
# "name (unit)", "name [unit]", or "name / unit" (the IUPAC quantity-calculus form)
_UNIT_RE = re.compile(r"^(?P<name>.*?)\s*(?:[(\[]\s*(?P<u1>[^)\]]*?)\s*[)\]]|/\s*(?P<u2>\S+))\s*$")
_MISSING = {"", "nan", "-nan", "+nan", "na", "n/a", "none", "null"}


class LabDataWarning(UserWarning):
    """A lab curve was repaired on reading: rows were dropped or re-ordered."""


@dataclass(frozen=True, eq=False)
class LabCurve:
    """A measured current-versus-time curve, in SI.

    Attributes
    ----------
    time_s : ndarray
        Times (s), strictly increasing, read-only.
    current_A : ndarray
        Currents (A) at ``time_s``, read-only.
    source : Path or None
        The file the curve was read from.
    columns : tuple of str
        The header names of the time and the current column, as written.
    units : tuple of str
        The units of those columns as written (``"s"`` and ``"A"`` when the
        header gives none).
    n_dropped : int
        Rows dropped on reading (non-finite values or a repeated time).
    comments : tuple of str
        The file's comment lines, without their comment character.

    Raises
    ------
    ParameterError
        When built directly from arrays that are not 1-D and of one length,
        not finite, not strictly increasing in time, or fewer than
        :data:`MIN_POINTS`.
    """

    time_s: np.ndarray
    current_A: np.ndarray
    source: Path | None = None
    columns: tuple[str, str] = ("time (s)", "current (A)")
    units: tuple[str, str] = ("s", "A")
    n_dropped: int = 0
    comments: tuple[str, ...] = field(default=(), repr=False)

    def __post_init__(self):
        try:
            t = np.array(self.time_s, dtype=float)
            i = np.array(self.current_A, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"{self._name}: times and currents must be numbers") from None
        if t.ndim != 1 or t.shape != i.shape:
            raise ParameterError(f"{self._name}: time and current must be 1-D arrays of one "
                                 f"length, got shapes {t.shape} and {i.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(i))):
            raise ParameterError(f"{self._name}: times and currents must be finite")
        if t.size < MIN_POINTS:
            raise ParameterError(f"{self._name}: only {t.size} valid points; at least "
                                 f"{MIN_POINTS} are needed")
        if np.any(np.diff(t) <= 0):
            raise ParameterError(f"{self._name}: times must be strictly increasing")
        t.flags.writeable = False
        i.flags.writeable = False
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "current_A", i)
        if self.source is not None:
            object.__setattr__(self, "source", Path(self.source))

    @property
    def _name(self) -> str:
        return str(self.source) if self.source is not None else "lab curve"

    @property
    def n_points(self) -> int:
        """Number of points of the curve."""
        return int(self.time_s.size)

    @property
    def is_synthetic(self) -> bool:
        """True if a comment line of the file says the data are synthetic."""
        return any("synthetic" in c.lower() for c in self.comments)

    def time_factor(self) -> float:
        """Seconds per unit of the file's time column."""
        return _factor(self.units[0], "s", self.columns[0], self._name)

    def current_factor(self) -> float:
        """Amperes per unit of the file's current column."""
        return _factor(self.units[1], "A", self.columns[1], self._name)


# --------------------------------------------------------------------------- parsing

def _split_name_unit(header: str) -> tuple[str, str | None]:
    """``"time (min)"`` -> ``("time", "min")``; ``"Current"`` -> ``("Current", None)``."""
    m = _UNIT_RE.match(header.strip())
    if m and m.group("name"):
        unit = m.group("u1") if m.group("u1") is not None else m.group("u2")
        return m.group("name").strip(), unit.strip()
    return header.strip(), None


def _normal(name: str) -> str:
    return " ".join(name.lower().replace("-", " ").split())


def _factor(unit: str, si: str, column: str, where: str) -> float:
    """Multiplier from ``unit`` to the SI unit ``si``, or InputFileError."""
    import pint

    from ..units import registry

    ureg = registry()
    text = unit.strip().replace("μ", "u").replace("µ", "u")  # Greek mu, micro sign
    what = {"s": "time", "A": "current"}[si]
    if not text:
        raise InputFileError(f"{where}: column {column!r} has an empty unit")
    try:
        q = ureg.Quantity(1.0, text)
    except (pint.errors.PintError, SyntaxError, ValueError, TypeError, AttributeError,
            KeyError, IndexError, AssertionError):
        raise InputFileError(f"{where}: unknown unit {unit!r} in column {column!r}") from None
    if q.dimensionality != ureg.Quantity(1.0, si).dimensionality:
        raise InputFileError(f"{where}: column {column!r} has unit {unit!r}, which is not a "
                             f"{what} (expected a unit like {si})")
    return float(q.to(si).magnitude)


def _delimiter(line: str) -> str | None:
    """Tab, comma or semicolon if the line contains one, else None (whitespace)."""
    for d in ("\t", ",", ";"):
        if d in line:
            return d
    return None


def _split(line: str, delim: str | None) -> list[str]:
    if delim is None:
        return line.split()
    return [cell.strip().strip('"').strip("'").strip() for cell in line.split(delim)]


def _split_header(line: str, delim: str | None, n_fields: int | None) -> list[str]:
    """Header names; whitespace headers may have names with spaces and units."""
    if delim is not None:
        return _split(line, delim)
    # two or more spaces between names: "time (s)   current (nA)"
    wide = [c for c in re.split(r"\s{2,}", line.strip()) if c]
    # single spaces: glue "(unit)" / "[unit]" to the name before it
    glued: list[str] = []
    for tok in line.split():
        if glued and tok[:1] in "([":
            glued[-1] += " " + tok
        else:
            glued.append(tok)
    for cand in (glued, wide):
        if n_fields is None or len(cand) == n_fields:
            return cand
    return glued


def _is_float(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return cell.strip().lower() in _MISSING - {""}
    return True


def _matches(name: str, names: tuple[str, ...]) -> bool:
    return _normal(_split_name_unit(name)[0]) in names


def _pick(headers: list[str], wanted, names: tuple[str, ...], what: str, option: str,
          where: str) -> int | None:
    """Index of the column ``wanted`` (a name or index) or auto-detected from ``names``."""
    if wanted is not None:
        if isinstance(wanted, (int, np.integer)) and not isinstance(wanted, bool):
            if not 0 <= wanted < len(headers):
                raise InputFileError(f"{where}: {option}={wanted} is out of range; the file "
                                     f"has {len(headers)} columns")
            return int(wanted)
        key = _normal(str(wanted))
        for k, h in enumerate(headers):
            if _normal(h) == key:
                return k
        hits = [k for k, h in enumerate(headers) if _normal(_split_name_unit(h)[0]) == key]
        if len(hits) == 1:
            return hits[0]
        if len(hits) > 1:
            raise InputFileError(f"{where}: {option}={wanted!r} matches several columns: "
                                 + ", ".join(repr(headers[k]) for k in hits))
        raise InputFileError(f"{where}: no column named {wanted!r} for {option} (columns: "
                             + ", ".join(repr(h) for h in headers) + ")")
    hits = [k for k, h in enumerate(headers) if _matches(h, names)]
    if not hits:  # a name that starts with the word, e.g. "Current Reading (A)"
        hits = [k for k, h in enumerate(headers)
                if (_normal(_split_name_unit(h)[0]).split() or [""])[0] == names[0]]
    if len(hits) > 1:
        raise InputFileError(f"{where}: several columns look like the {what} column ("
                             + ", ".join(repr(headers[k]) for k in hits)
                             + f"); choose one with {option}")
    return hits[0] if hits else None


def _n_fields(line: str | None) -> int | None:
    return None if line is None else len(_split(line, _delimiter(line)))


def _names_columns(cells: list[str], wanted: list[str]) -> bool:
    """Do these header cells name a time or current column (or a chosen one)?"""
    if any(_matches(c, TIME_NAMES) or _matches(c, CURRENT_NAMES) for c in cells):
        return True
    names = {_normal(c) for c in cells} | {_normal(_split_name_unit(c)[0]) for c in cells}
    return any(_normal(w) in names for w in wanted)


def _read_text(path: Path) -> str:
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputFileError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise InputFileError(f"{path}: is a folder, not a data file") from None
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if b"\x00" in raw:
        raise InputFileError(f"{path}: not a text file (it contains NUL bytes)")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")  # instrument software on Windows; never fails


def read_curve(path: str | os.PathLike, *, time_col: str | int | None = None,
               current_col: str | int | None = None) -> LabCurve:
    """Read a measured I–t curve from a CSV, TSV or whitespace-separated file.

    Parameters
    ----------
    path : path-like
        The file.  Lines starting with ``#``, ``%`` or ``;`` are comments.
        The header is the first other line that names a time or a current
        column; lines before it (an instrument's metadata) are skipped.  If
        the data start without such a line, the last comment line above
        them is the header when it names the columns (as
        ``numpy.savetxt(header=...)`` writes it).
        Fields are separated by tabs, commas or semicolons (the first of
        these found in the header), otherwise by whitespace.  With
        semicolons, a decimal comma is accepted.
    time_col, current_col : str or int, optional
        The column to use, by header name (with or without its unit,
        case-insensitive) or 0-based index.  By default the columns are
        found by name: time is ``time``, ``t``, ``relative time``,
        ``elapsed time``, ... (:data:`TIME_NAMES`), current is ``current``,
        ``I``, ``curr``, ... (:data:`CURRENT_NAMES`).

    Returns
    -------
    LabCurve
        Times and currents in SI, sorted by time.

    Raises
    ------
    InputFileError
        The file is missing or empty; has no current (or time) column; a
        cell of those columns is not a number (the message gives its line);
        a unit is unknown or not a time or current; fewer than
        :data:`MIN_POINTS` valid points remain.

    Warns
    -----
    LabDataWarning
        Once, counting the rows that were out of order (sorted), had a
        missing or non-finite value, or repeated an earlier time (dropped,
        the first occurrence of a time is kept).

    Notes
    -----
    Units come from the header: ``time (s)``, ``t [min]``, ``current (nA)``,
    ``I [uA]``, ``I (µA)``, ``Current / A``; any unit pint knows is
    accepted.  A column without a unit is taken to be in seconds or
    amperes, as source meters (Keithley's ``Time, Current, Voltage``
    exports, for instance) write them.  A row of units right under the
    header (``s, nA``; no cell a number) is read as the columns' units.
    Times must be numbers (elapsed time), not dates.  Reading takes
    O(n log n) time for n rows (the sort).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "iv.csv"
    >>> _ = p.write_text("t [min], I (nA)\\n" + "".join(f"{k}, {2 * k}\\n" for k in range(6)))
    >>> curve = read_curve(p)
    >>> float(curve.time_s[-1]), float(curve.current_A[-1])
    (300.0, 1e-08)
    """
    path = Path(path)
    where = str(path)
    lines, comments = _lines(_read_text(path), where)
    wanted = [w for w in (time_col, current_col) if isinstance(w, str)]
    header_no, header_line, data = _find_header(lines, comments, wanted, where)
    delim = _delimiter(header_line)
    headers = _split_header(header_line, delim,
                            len(_split(data[0][1], delim)) if data else None)

    ic = _pick(headers, current_col, CURRENT_NAMES, "current", "current_col", where)
    if ic is None:
        raise InputFileError(f"{where}: no current column (columns: "
                             + ", ".join(repr(h) for h in headers)
                             + "); name it 'current (A)' or choose one with current_col")
    it = _pick(headers, time_col, TIME_NAMES, "time", "time_col", where)
    if it is None:
        raise InputFileError(f"{where}: no time column (columns: "
                             + ", ".join(repr(h) for h in headers)
                             + "); name it 'time (s)' or choose one with time_col")
    if it == ic:
        raise InputFileError(f"{where}: the time and the current column are the same "
                             f"({headers[it]!r})")
    units, factors, data = _units(headers, (it, ic), data, delim, where)
    if not data:
        raise InputFileError(f"{where}: no data rows below the header (line {header_no}); "
                             f"at least {MIN_POINTS} points are needed")
    t_raw, i_raw = _parse(data, delim, headers, it, ic, header_no, where)
    return _clean(t_raw * factors[0], i_raw * factors[1], path,
                  (headers[it], headers[ic]), units, tuple(c for _, c in comments))


Line = tuple[int, str]  # (line number, stripped text)


def _lines(text: str, where: str) -> tuple[list[Line], list[Line]]:
    """Non-blank lines, split into content lines and comment lines (without the mark)."""
    comments: list[Line] = []
    lines: list[Line] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s:
            continue
        if s[0] in _COMMENT_CHARS:
            comments.append((lineno, s[1:].strip()))
        else:
            lines.append((lineno, s))
    if not lines:
        raise InputFileError(f"{where}: empty file (no data, only blank or comment lines)"
                             if comments else f"{where}: empty file")
    return lines, comments


def _find_header(lines: list[Line], comments: list[Line], wanted: list[str],
                 where: str) -> tuple[int, str, list[Line]]:
    """The header's line number and text, and the lines below it."""
    for idx, (lineno, s) in enumerate(lines):
        nxt = lines[idx + 1][1] if idx + 1 < len(lines) else None
        cells = _split_header(s, _delimiter(s), _n_fields(nxt))
        if all(_is_number(c) for c in cells):
            break  # data began without a header line that names the columns
        if _names_columns(cells, wanted):
            return lineno, s, lines[idx + 1:]
    first_no, first = lines[0]
    # numpy.savetxt(header=...) and many lab scripts put the header in the last
    # comment line above the data
    above = [(n, c) for n, c in comments if n < first_no]
    if above:
        no, text = above[-1]
        cells = _split_header(text, _delimiter(text), _n_fields(first))
        if len(cells) == _n_fields(first) and _names_columns(cells, wanted):
            return no, text, lines
    if all(_is_number(c) for c in _split(first, _delimiter(first))):
        raise InputFileError(f"{where}: no header line naming the columns (line {first_no} "
                             "is already data); add one such as 'time (s), current (A)'")
    raise InputFileError(f"{where}: no current column (no line names a time or current "
                         f"column; line {first_no} is {first[:60]!r})")


def _units(headers: list[str], cols: tuple[int, int], data: list[Line], delim, where):
    """Units and SI factors of the time and current column; the data without a units row.

    The unit comes from the header cell, else from a row of units right under
    the header (no cell of it a number), else it is SI (s, A).
    """
    row_units: dict[int, str] = {}
    if data:
        first = _split(data[0][1], delim)
        cells = [c.replace(",", ".") if delim == ";" else c for c in first]
        if (len(first) > max(cols) and not any(_is_float(c) for c in cells)
                and not all(c.lower() in _MISSING for c in cells)):
            row_units = {k: first[k].strip("()[] ") for k in cols}
            units_line = data[0][0]
            data = data[1:]
    units, factors = [], []
    for k, si in zip(cols, ("s", "A"), strict=True):
        unit = _split_name_unit(headers[k])[1]
        if unit is None:
            unit = row_units.get(k) or si
        elif k in row_units:
            raise InputFileError(f"{where}: line {units_line}: column {headers[k]!r} has a "
                                 f"unit in its name and another, {row_units[k]!r}, below")
        factors.append(_factor(unit, si, headers[k], where))
        units.append(unit)
    return (units[0], units[1]), factors, data


def _parse(data: list[Line], delim, headers: list[str], it: int, ic: int, header_no: int,
           where: str) -> tuple[np.ndarray, np.ndarray]:
    """The time and current cells of every data line as floats (NaN where missing)."""
    decimal_comma = delim == ";"
    t_raw = np.empty(len(data))
    i_raw = np.empty(len(data))
    need = max(it, ic) + 1
    for row, (lineno, s) in enumerate(data):
        cells = _split(s, delim)
        if len(cells) < need:
            raise InputFileError(f"{where}: line {lineno} has {len(cells)} fields, but the "
                                 f"{'time' if it >= len(cells) else 'current'} column is "
                                 f"field {need} of the header (line {header_no})")
        for k, out, label in ((it, t_raw, "time"), (ic, i_raw, "current")):
            cell = cells[k].replace(",", ".") if decimal_comma else cells[k]
            try:
                out[row] = float(cell)
            except ValueError:
                if cell.strip().lower() not in _MISSING:
                    raise InputFileError(
                        f"{where}: line {lineno} (data row {row + 1}): non-numeric {label} "
                        f"cell {cells[k][:40]!r} in column {headers[k]!r}") from None
                out[row] = math.nan
    return t_raw, i_raw


def _clean(t: np.ndarray, i: np.ndarray, path: Path, columns, units, comments) -> LabCurve:
    """Sort by time, drop non-finite rows and repeated times, warn once with the counts."""
    where = str(path)
    ok = np.isfinite(t) & np.isfinite(i)
    n_nan = int(np.count_nonzero(~ok))
    t, i = t[ok], i[ok]
    n_unsorted = int(np.count_nonzero(np.diff(t) < 0))
    order = np.argsort(t, kind="stable")
    t, i = t[order], i[order]
    first = np.ones(t.size, dtype=bool)
    first[1:] = np.diff(t) > 0
    n_dup = int(np.count_nonzero(~first))
    t, i = t[first], i[first]
    if t.size < MIN_POINTS:
        raise InputFileError(f"{where}: only {t.size} valid points; at least {MIN_POINTS} "
                             "are needed")
    if n_nan or n_unsorted or n_dup:
        parts = []
        if n_unsorted:
            parts.append(f"sorted the rows by time ({n_unsorted} were earlier than the "
                         "row before them)")
        dropped = []
        if n_nan:
            dropped.append(f"{n_nan} with a missing or non-finite value")
        if n_dup:
            dropped.append(f"{n_dup} repeating an earlier time")
        if dropped:
            parts.append(f"dropped {n_nan + n_dup} rows (" + ", ".join(dropped) + ")")
        warnings.warn(f"{where}: " + "; ".join(parts) + f"; {t.size} points remain",
                      LabDataWarning, stacklevel=3)
    return LabCurve(t, i, path, columns, units, n_nan + n_dup, comments)
