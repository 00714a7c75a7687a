"""Reading a measured current-versus-time curve from a text file.

Source meters and lab scripts write I–t curves as CSV, TSV or
whitespace-separated columns, often after a preamble of comment or
metadata lines, with the units in the column names (``time (s)``,
``t [min]``, ``current (nA)``, ``I [uA]``, ``Current / A``), sometimes with
clock timestamps instead of elapsed seconds, without a header, in UTF-16,
with decimal commas, or with an instrument's overflow marker (9.9E37) where
there was no reading.  :func:`read_curve` finds the time, current (and, when
asked, voltage) columns, converts them to SI through pint, drops the rows
that hold no reading, says what it assumed, and returns a :class:`LabCurve`.
"""

from __future__ import annotations

import math
import os
import re
import stat
import warnings
from pathlib import Path

import numpy as np

from .._errors import InputFileError, ParameterError
from ._cells import (
    _MARKER,
    _MARKER_TEXT,
    _MISSING,
    _MISSING_KIND,
    EXCEL_DAYS,
    OVERFLOW_MARKERS,
    _is_datum,
    _normal,
    _number,
    _option,
    _split_name_unit,
    _timestamp,
    _to_si,
    _unit_option,
)
from ._curve import MIN_POINTS, AssumedUnitWarning, LabCurve, LabDataWarning

__all__ = ["CURRENT_NAMES", "EXCEL_DAYS", "MIN_POINTS", "OVERFLOW_MARKERS", "TIME_NAMES",
           "VOLTAGE_NAMES", "AssumedUnitWarning", "LabCurve", "LabDataWarning", "read_curve"]


#: Column names (lower case, unit removed) taken to be the time column.
TIME_NAMES = ("time", "t", "relative time", "elapsed time", "elapsed", "timestamp",
              "time stamp", "etch time", "time_s", "seconds", "date/time", "datetime",
              "date time", "date")
#: Column names (lower case, unit removed) taken to be the current column.
CURRENT_NAMES = ("current", "i", "curr", "measured current", "current reading", "imeas",
                 "i_meas", "smu current", "smua.measure.i", "smub.measure.i", "id")
#: Column names (lower case, unit removed) taken to be the voltage column.
VOLTAGE_NAMES = ("voltage", "v", "bias", "bias voltage", "source voltage", "vsource",
                 "v_source", "vmeas", "v_meas", "smu voltage", "smua.measure.v",
                 "smub.measure.v", "smua.source.v", "smub.source.v", "voltage reading",
                 "applied voltage")


#: Largest lab file read (bytes): some ten million rows of time and current.
MAX_LAB_BYTES = 1 << 28
_COMMENT_CHARS = ("#", "%", ";")
# Date and time separated by spaces: kept in one field of a whitespace table
_DATE_SPACE_TIME = re.compile(r"(\d{4}[-/]\d{2}[-/]\d{2}) +(\d{1,2}:\d{2})")

_ROLES = ("time", "current", "voltage")
#: How :func:`read_curve` names its options in messages; the CLI passes its flags.
KEYWORDS = {"time_col": "time_col", "current_col": "current_col",
            "voltage_col": "voltage_col", "columns": "columns", "time_unit": "time_unit",
            "current_unit": "current_unit", "voltage_unit": "voltage_unit"}


# --------------------------------------------------------------------------- parsing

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


def _matches(name: str, names: tuple[str, ...]) -> bool:
    return _normal(_split_name_unit(name)[0]) in names


def _pick(headers: list[str], wanted, names: tuple[str, ...], what: str, key: str,
          where: str, opts: dict) -> int | None:
    """Index of the column ``wanted`` (a name or index) or auto-detected from ``names``."""
    option = _option(opts, key)
    if wanted is not None:
        if isinstance(wanted, (int, np.integer)) and not isinstance(wanted, bool):
            if not 0 <= wanted < len(headers):
                raise InputFileError(f"{where}: {_option(opts, key, wanted)} is out of range; "
                                     f"the file has {len(headers)} columns")
            return int(wanted)
        key_name = _normal(str(wanted))
        for k, h in enumerate(headers):
            if _normal(h) == key_name:
                return k
        hits = [k for k, h in enumerate(headers) if _normal(_split_name_unit(h)[0]) == key_name]
        if len(hits) == 1:
            return hits[0]
        if len(hits) > 1:
            raise InputFileError(f"{where}: {_option(opts, key, wanted)} matches several "
                                 "columns: " + ", ".join(repr(headers[k]) for k in hits))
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
        info = path.stat()
        if stat.S_ISDIR(info.st_mode):
            raise IsADirectoryError(path)
        if not stat.S_ISREG(info.st_mode):
            raise InputFileError(f"{path}: not a regular file (a lab curve is a text file)")
        if info.st_size > MAX_LAB_BYTES:
            raise InputFileError(f"{path}: {info.st_size} bytes; the limit is {MAX_LAB_BYTES} "
                                 "(some ten million rows); cut the file or thin it")
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputFileError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise InputFileError(f"{path}: is a folder, not a data file") from None
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read ({exc.strerror or exc})") from None
    # UTF-16 ("Unicode text" of Excel and LabVIEW): with a byte-order mark, or
    # recognised by a zero byte in every other place of the first characters
    head = raw[:200]
    encoding = None
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        encoding = "utf-16"
    elif len(head) >= 4 and len(raw) % 2 == 0:
        if not any(head[1::2]) and all(head[0::2]):
            encoding = "utf-16-le"
        elif not any(head[0::2]) and all(head[1::2]):
            encoding = "utf-16-be"
    if encoding is not None:
        try:
            text = raw.decode(encoding)
        except UnicodeDecodeError:
            raise InputFileError(f"{path}: not a text file (it starts like UTF-16 but does "
                                 "not decode as such)") from None
        if "\x00" in text:
            raise InputFileError(f"{path}: not a text file (it contains NUL characters)")
        return text
    if b"\x00" in raw:
        raise InputFileError(f"{path}: not a text file (it contains NUL bytes)")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")  # instrument software on Windows; never fails


def read_curve(path: str | os.PathLike, *, time_col: str | int | None = None,
               current_col: str | int | None = None, voltage_col: str | int | None = None,
               columns=None, time_unit: str | None = None, current_unit: str | None = None,
               voltage_unit: str | None = None) -> LabCurve:
    """Read a measured I–t curve from a CSV, TSV or whitespace-separated file.

    Parameters
    ----------
    path : path-like
        The file (UTF-8, Latin-1 or UTF-16).  Lines starting with ``#``,
        ``%`` or ``;`` are comments.  The header is the first other line
        that names a time or a current column; lines before it (an
        instrument's metadata) are skipped.  If the data start without such
        a line, the last comment line above them is the header when it
        names the columns (as ``numpy.savetxt(header=...)`` writes it).
        Fields are separated by tabs, commas or semicolons (the first of
        these found in the header), otherwise by whitespace.  Unless commas
        separate the fields, a decimal comma is accepted.
    time_col, current_col : str or int, optional
        The column to use, by header name (with or without its unit,
        case-insensitive) or 0-based index.  By default the columns are
        found by name: time is ``time``, ``t``, ``relative time``,
        ``elapsed time``, ``timestamp``, ... (:data:`TIME_NAMES`), current
        is ``current``, ``I``, ``curr``, ... (:data:`CURRENT_NAMES`).
    voltage_col : str or int, optional
        Read a voltage column as well: a name or index, or ``"auto"`` to
        find it by name (``voltage``, ``V``, ``bias``, ...,
        :data:`VOLTAGE_NAMES`).  By default no voltage is read.
    columns : str or sequence of str, optional
        For a file without a header: what its columns are, in order, e.g.
        ``"time,current"`` or ``("time", "current", "voltage")``; ``-``
        skips a column.  Every line (except comments) is then data.
    time_unit, current_unit, voltage_unit : str, optional
        The unit of a column whose header gives none (``"min"``, ``"nA"``).
        ``time_unit="excel"`` reads the times as Excel serial day numbers.
        A unit that contradicts the header's is an error.

    Returns
    -------
    LabCurve
        Times and currents in SI, sorted by time.

    Raises
    ------
    InputFileError
        The file is missing, empty or binary; has no current (or time)
        column; a cell of those columns is not a number (the message gives
        its line); a unit is unknown, not a time or current, or contradicts
        the header; fewer than :data:`MIN_POINTS` valid points remain.
    ParameterError
        A bad ``columns`` or unit option.

    Warns
    -----
    AssumedUnitWarning
        Once, in one line, when a column has no unit and none was given:
        seconds, amperes and volts are assumed.
    LabDataWarning
        Once, counting the rows that were out of order (sorted), held an
        instrument's overflow or no-reading marker (``|x| >= 9.9e37``,
        ``OVERFLOW``, ``Inf``), had a missing value (empty, ``NaN``), or
        repeated an earlier time (dropped; the first occurrence of a time is
        kept), with the line numbers of the dropped rows.

    Notes
    -----
    Units come from the header: ``time (s)``, ``t [min]``, ``current (nA)``,
    ``I [uA]``, ``I (µA)`` (micro sign or Greek mu), ``Current / A``; any
    unit pint knows is accepted.  A row of units right under the header
    (``s, nA``; no cell a number) is read as the columns' units.  A column
    without a unit is taken to be in seconds or amperes, as source meters
    (Keithley's ``Time, Current, Voltage`` exports, for instance) write
    them, and a warning says so.  A time column of clock timestamps
    (``2024-05-03 14:22:10.5``, ``2024-05-03T14:22:10Z``) becomes seconds
    from the earliest row; so do Excel serial days (``time_unit="excel"``,
    or a column named ``date``/``datetime`` without a unit whose values are
    Excel dates of 1970-2100, which a warning notes).  Reading takes
    O(n log n) time for n rows (the sort).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "iv.csv"
    >>> _ = p.write_text("t [min], I (nA)\\n" + "".join(f"{k}, {2 * k}\\n" for k in range(6)))
    >>> curve = read_curve(p)
    >>> float(curve.time_s[-1]), float(curve.current_A[-1])
    (300.0, 1e-08)

    See Also
    --------
    write_curve : Writes a file it reads.
    LabCurve : What it returns.
    """
    return _read_curve(path, KEYWORDS, time_col=time_col, current_col=current_col,
                       voltage_col=voltage_col, columns=columns, time_unit=time_unit,
                       current_unit=current_unit, voltage_unit=voltage_unit)


def _read_curve(path, names: dict, *, time_col=None, current_col=None, voltage_col=None,
                columns=None, time_unit=None, current_unit=None, voltage_unit=None,
                stacklevel: int = 3) -> LabCurve:
    """:func:`read_curve`, with the options named as ``names`` says in messages.

    ``stacklevel`` is that of a warning issued here: 3 when called from
    :func:`read_curve`, 2 when called directly.
    """
    path = Path(path)
    where = str(path)
    given_units = {"time": _unit_option(time_unit, "time_unit", names),
                   "current": _unit_option(current_unit, "current_unit", names),
                   "voltage": _unit_option(voltage_unit, "voltage_unit", names)}
    roles = _column_roles(columns, names) if columns is not None else None
    if roles is not None:
        for key, value in (("time_col", time_col), ("current_col", current_col)):
            if value is not None:
                raise ParameterError(f"{_option(names, key)}: give either "
                                     f"{_option(names, 'columns')} or the column options, "
                                     "not both")
    lines, comments = _lines(_read_text(path), where)
    if roles is not None:
        header_no, headers, data, delim = _headerless(lines, roles, where, names)
        cols = {r: roles.index(r) for r in _ROLES if r in roles}
        if voltage_col is not None and "voltage" not in cols:
            raise ParameterError(f"{_option(names, 'voltage_col')}: name the voltage column "
                                 f"in {_option(names, 'columns')} instead")
    else:
        wanted = [w for w in (time_col, current_col, voltage_col)
                  if isinstance(w, str) and w != "auto"]
        header_no, header_line, data = _find_header(lines, comments, wanted, where, names)
        delim = _delimiter(header_line)
        headers = _split_header(header_line, delim,
                                len(_split(data[0][1], delim)) if data else None)
        cols = _pick_columns(headers, time_col, current_col, voltage_col, where, names)
    units, data = _units(headers, cols, data, delim, where)
    if not data:
        raise InputFileError(f"{where}: no data rows below the header (line {header_no}); "
                             f"at least {MIN_POINTS} points are needed")
    raw = _parse(data, delim, headers, cols, header_no, where)
    values, units, notes, assumed = _to_si(raw, headers, cols, units, given_units, where,
                                           names)
    if assumed:
        warnings.warn(f"{where}: " + "; ".join(assumed), AssumedUnitWarning,
                      stacklevel=stacklevel)
    return _clean(values, raw["kind"], raw["line"], path,
                  (headers[cols["time"]], headers[cols["current"]]),
                  (units["time"], units["current"]),
                  headers[cols["voltage"]] if "voltage" in cols else None,
                  tuple(c for _, c in comments), tuple(notes), stacklevel + 1)


def _column_roles(columns, names: dict) -> list[str | None]:
    """``"time,current,-,voltage"`` -> ``["time", "current", None, "voltage"]``."""
    option = _option(names, "columns")
    items = columns.split(",") if isinstance(columns, str) else list(columns)
    roles: list[str | None] = []
    for item in items:
        role = str(item).strip().lower()
        if role in ("-", "_", "skip", ""):
            roles.append(None)
        elif role in _ROLES:
            if role in roles:
                raise ParameterError(f"{option}: {role} given twice in {columns!r}")
            roles.append(role)
        else:
            raise ParameterError(f"{option}: unknown column {item!r}; expected time, current, "
                                 "voltage or - (skip), e.g. time,current")
    if "time" not in roles or "current" not in roles:
        raise ParameterError(f"{option}: must name a time and a current column, e.g. "
                             f"time,current (got {columns!r})")
    return roles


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
            # "2024-05-03 14:22:10" stays one field when spaces separate the fields
            lines.append((lineno, _DATE_SPACE_TIME.sub(r"\1T\2", s)))
    if not lines:
        raise InputFileError(f"{where}: empty file (no data, only blank or comment lines)"
                             if comments else f"{where}: empty file")
    return lines, comments


def _headerless(lines: list[Line], roles, where: str, names: dict):
    """Header, data and delimiter of a file whose columns ``roles`` names."""
    first_no, first = lines[0]
    delim = _delimiter(first)
    cells = _split(first, delim)
    if not all(_is_datum(c, delim) for c in cells):
        raise InputFileError(
            f"{where}: line {first_no} is not data ({first[:60]!r}); "
            f"{_option(names, 'columns')} is for files without a header: choose the columns "
            f"of this one with {_option(names, 'time_col')} and {_option(names, 'current_col')}")
    if len(cells) < len(roles):
        raise InputFileError(f"{where}: line {first_no} has {len(cells)} fields, but "
                             f"{_option(names, 'columns')} names {len(roles)}")
    headers = [r if r else f"column {k + 1}" for k, r in enumerate(roles)]
    headers += [f"column {k + 1}" for k in range(len(roles), len(cells))]
    return 0, headers, lines, delim


def _find_header(lines: list[Line], comments: list[Line], wanted: list[str],
                 where: str, names: dict) -> tuple[int, str, list[Line]]:
    """The header's line number and text, and the lines below it."""
    for idx, (lineno, s) in enumerate(lines):
        nxt = lines[idx + 1][1] if idx + 1 < len(lines) else None
        delim = _delimiter(s)
        cells = _split_header(s, delim, _n_fields(nxt))
        if all(_is_datum(c, delim) for c in cells):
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
    delim = _delimiter(first)
    if all(_is_datum(c, delim) for c in _split(first, delim)):
        raise InputFileError(f"{where}: no header line naming the columns (line {first_no} "
                             "is already data); add one such as 'time (s), current (A)' or "
                             f"say what the columns are with {_option(names, 'columns')}")
    raise InputFileError(f"{where}: no current column (no line names a time or current "
                         f"column; line {first_no} is {first[:60]!r}); choose them with "
                         f"{_option(names, 'time_col')} and {_option(names, 'current_col')}")


def _pick_columns(headers, time_col, current_col, voltage_col, where, names) -> dict:
    """Indices of the time, current and (if asked) voltage column."""
    listed = ", ".join(repr(h) for h in headers)
    ic = _pick(headers, current_col, CURRENT_NAMES, "current", "current_col", where, names)
    if ic is None:
        raise InputFileError(f"{where}: no current column (columns: {listed}); name it "
                             f"'current (A)' or choose one with {_option(names, 'current_col')}")
    it = _pick(headers, time_col, TIME_NAMES, "time", "time_col", where, names)
    if it is None:
        raise InputFileError(f"{where}: no time column (columns: {listed}); name it "
                             f"'time (s)' or choose one with {_option(names, 'time_col')}")
    if it == ic:
        raise InputFileError(f"{where}: the time and the current column are the same "
                             f"({headers[it]!r})")
    cols = {"time": it, "current": ic}
    if voltage_col is not None:
        iv = _pick(headers, None if voltage_col == "auto" else voltage_col, VOLTAGE_NAMES,
                   "voltage", "voltage_col", where, names)
        if iv is None:
            raise InputFileError(f"{where}: no voltage column (columns: {listed}); name it "
                                 f"'voltage (V)' or choose one with "
                                 f"{_option(names, 'voltage_col')}")
        if iv in (it, ic):
            raise InputFileError(f"{where}: the voltage column {headers[iv]!r} is also the "
                                 f"{'time' if iv == it else 'current'} column")
        cols["voltage"] = iv
    return cols


def _units(headers: list[str], cols: dict, data: list[Line], delim, where):
    """The units written for each column (None where none is), and the data without a units row.

    The unit comes from the header cell, else from a row of units right under
    the header (no cell of it a number or a timestamp; "nA" is a unit there,
    not "not available").
    """
    row_units: dict[int, str] = {}
    units_line = None
    if data:
        first = _split(data[0][1], delim)
        if (len(first) > max(cols.values())
                and not any(_number(c, delim) is not None or _timestamp(c) for c in first)
                and not all(c.lower() in _MISSING | _MARKER_TEXT for c in first)):
            row_units = {k: first[k].strip("()[] ") for k in cols.values()}
            units_line = data[0][0]
            data = data[1:]
    units: dict[str, str | None] = {}
    for role, k in cols.items():
        unit = _split_name_unit(headers[k])[1]
        if unit is None:
            unit = row_units.get(k) or None
        elif k in row_units:
            raise InputFileError(f"{where}: line {units_line}: column {headers[k]!r} has a "
                                 f"unit in its name and another, {row_units[k]!r}, below")
        units[role] = unit
    return units, data


def _parse(data: list[Line], delim, headers: list[str], cols: dict, header_no: int,
           where: str) -> dict:
    """The cells of the chosen columns of every data line.

    Returns a dict: for each role an object array of floats or timestamps
    (NaN where there is no value), ``kind`` (worst cell kind of each row)
    and ``line`` (the line numbers), and ``stamps`` (True if the time
    column holds clock timestamps).
    """
    n = len(data)
    need = max(cols.values()) + 1
    out = {role: np.empty(n) for role in cols}
    kind = np.zeros(n, dtype=np.int8)
    line = np.empty(n, dtype=np.int64)
    stamps: list | None = None
    it = cols["time"]
    for row, (lineno, s) in enumerate(data):
        line[row] = lineno
        cells = _split(s, delim)
        if len(cells) < need:
            short = min((r for r, k in cols.items() if k >= len(cells)), key=cols.get)
            raise InputFileError(f"{where}: line {lineno} has {len(cells)} fields, but the "
                                 f"{short} column is field {cols[short] + 1} of the header"
                                 + (f" (line {header_no})" if header_no else ""))
        for role, k in cols.items():
            cell = cells[k]
            low = cell.strip().lower()
            x = _number(cell, delim)
            if x is not None:
                if math.isnan(x):
                    kind[row] = max(kind[row], _MISSING_KIND)
                elif not abs(x) < OVERFLOW_MARKERS:  # also +-inf
                    kind[row] = _MARKER
                    x = math.nan
                elif k == it and stamps is not None:
                    raise InputFileError(f"{where}: line {lineno} (data row {row + 1}): the "
                                         f"time column {headers[k]!r} holds timestamps, but "
                                         f"this cell is a number, {cell[:40]!r}")
            elif low in _MISSING:
                x = math.nan
                kind[row] = max(kind[row], _MISSING_KIND)
            elif low in _MARKER_TEXT:
                x = math.nan
                kind[row] = _MARKER
            elif k == it and (stamp := _timestamp(cell)) is not None:
                if stamps is None:
                    if np.any(np.isfinite(out["time"][:row])):
                        raise InputFileError(
                            f"{where}: line {lineno} (data row {row + 1}): the time column "
                            f"{headers[k]!r} holds numbers above, but this cell is a "
                            f"timestamp, {cell[:40]!r}")
                    stamps = [None] * n
                stamps[row] = stamp
                x = 0.0  # the seconds are filled in by _to_si
            else:
                raise InputFileError(
                    f"{where}: line {lineno} (data row {row + 1}): non-numeric {role} "
                    f"cell {cell[:40]!r} in column {headers[k]!r}")
            out[role][row] = x
    return {**out, "kind": kind, "line": line, "stamps": stamps}


def _lines_text(lines: np.ndarray, limit: int = 8) -> str:
    """``"line 12"``, ``"lines 12, 57, 200"``, ``"lines 3, 4, ... (40 in all)"``."""
    shown = ", ".join(str(int(n)) for n in lines[:limit])
    more = f", ... ({lines.size} in all)" if lines.size > limit else ""
    return ("line " if lines.size == 1 else "lines ") + shown + more


def _clean(values: dict, kind: np.ndarray, line: np.ndarray, path: Path, columns, units,
           voltage_column, comments, notes, stacklevel: int) -> LabCurve:
    """Drop rows without a reading and repeated times, sort by time, warn once with counts."""
    where = str(path)
    t, i = values["time"], values["current"]
    v = values.get("voltage")
    finite = np.isfinite(t) & np.isfinite(i)
    if v is not None:
        finite &= np.isfinite(v)
    marker = kind == _MARKER
    missing = ~finite & ~marker
    drop_marker, drop_missing = line[marker], line[missing]
    ok = ~marker & ~missing
    t, i, line = t[ok], i[ok], line[ok]
    v = v[ok] if v is not None else None
    n_unsorted = int(np.count_nonzero(np.diff(t) < 0))
    order = np.argsort(t, kind="stable")
    t, i, line = t[order], i[order], line[order]
    v = v[order] if v is not None else None
    first = np.ones(t.size, dtype=bool)
    first[1:] = np.diff(t) > 0
    drop_dup = np.sort(line[~first])
    t, i = t[first], i[first]
    v = v[first] if v is not None else None
    n_drop = drop_marker.size + drop_missing.size + drop_dup.size
    if t.size < MIN_POINTS:
        why = f" after dropping {n_drop} rows" if n_drop else ""
        raise InputFileError(f"{where}: only {t.size} valid points{why}; at least "
                             f"{MIN_POINTS} are needed")
    if n_drop or n_unsorted:
        parts = []
        dropped = []
        if drop_marker.size:
            dropped.append(f"{drop_marker.size} with an instrument overflow or no-reading "
                           f"marker such as 9.9E37 or OVERFLOW ({_lines_text(drop_marker)})")
        if drop_missing.size:
            dropped.append(f"{drop_missing.size} with a missing or non-finite value "
                           f"({_lines_text(drop_missing)})")
        if drop_dup.size:
            dropped.append(f"{drop_dup.size} repeating an earlier time "
                           f"({_lines_text(drop_dup)})")
        if dropped:
            parts.append(f"dropped {n_drop} row{'s' if n_drop > 1 else ''}: "
                         + ", ".join(dropped))
        if n_unsorted:
            parts.append(f"sorted the rows by time ({n_unsorted} were earlier than the "
                         "row before them)")
        warnings.warn(f"{where}: " + "; ".join(parts) + f"; {t.size} points remain",
                      LabDataWarning, stacklevel=stacklevel)
    return LabCurve(t, i, path, columns, units, int(n_drop), comments, v, voltage_column,
                    notes)
