"""A measured current-versus-time curve in SI, and the warnings of its reading."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._errors import InputFileError, ParameterError
from ..units import registry

__all__ = ["MIN_POINTS", "AssumedUnitWarning", "LabCurve", "LabDataWarning"]

#: Fewest valid (finite, distinct-time) points a curve must have.  A fit has
#: three parameters; five points leave two degrees of freedom for the noise.
MIN_POINTS = 5


class LabDataWarning(UserWarning):
    """A lab curve was repaired on reading: rows were dropped or re-ordered.

    See Also
    --------
    read_curve : Says what it dropped or sorted.
    AssumedUnitWarning : A column without a unit.

    Examples
    --------
    >>> import pathlib, tempfile, warnings
    >>> from condperc import labdata
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "unsorted.csv"
    >>> rows = "".join(f"{k}, {k * 2}\\n" for k in (0, 2, 1, 3, 4, 5, 6))
    >>> _ = p.write_text("t (s), I (nA)\\n" + rows)
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     curve = labdata.read_curve(p)
    >>> [type(w.message).__name__ for w in caught], curve.time_s.tolist()
    (['LabDataWarning'], [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    """


class AssumedUnitWarning(LabDataWarning):
    """A column of a lab curve has no unit, and one was assumed.

    See Also
    --------
    read_curve : Names the column and the unit it assumed.
    LabDataWarning : Rows repaired on reading.

    Examples
    --------
    >>> import pathlib, tempfile, warnings
    >>> from condperc import labdata
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "bare.csv"
    >>> _ = p.write_text("time,current\\n" + "".join(f"{k},{k * 1e-9}\\n" for k in range(6)))
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     _ = labdata.read_curve(p)
    >>> {type(w.message).__name__ for w in caught}
    {'AssumedUnitWarning'}
    """


@dataclass(frozen=True, eq=False)
class LabCurve:
    """A measured current-versus-time curve, in SI.

    Attributes
    ----------
    time_s : ndarray
        Times (s), strictly increasing, read-only.  From a column of clock
        timestamps or Excel serial days: seconds from the earliest row.
    current_A : ndarray
        Currents (A) at ``time_s``, read-only.
    source : Path or None
        The file the curve was read from.
    columns : tuple of str
        The header names of the time and the current column, as written.
    units : tuple of str
        The units of those columns (``"s"`` and ``"A"`` when the header
        gives none; ``"s"`` for a timestamp column, whose values are
        converted to seconds from the earliest row).
    n_dropped : int
        Rows dropped on reading (an overflow marker, a missing value or a
        repeated time).
    comments : tuple of str
        The file's comment lines, without their comment character.
    voltage_V : ndarray or None
        The voltage (V) at ``time_s``, when a voltage column was read.
    voltage_column : str or None
        Its header name.
    notes : tuple of str
        One line for each thing the reader assumed or converted (a unit
        taken as SI, timestamps turned into seconds).

    Raises
    ------
    ParameterError
        When built directly from arrays that are not 1-D and of one length,
        not finite, not strictly increasing in time, or fewer than
        :data:`MIN_POINTS`.

    See Also
    --------
    read_curve : Reads one from a file.
    synthetic_curve : A made-up one with known scales.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc import labdata
    >>> model = labdata.demo_model()
    >>> curve = labdata.synthetic_curve(model, time_scale_s=120.0, time_offset_s=60.0,
    ...                                 noise_A=5e-5, rng=1, times_s=np.linspace(0, 1800, 120))
    >>> curve.time_s.size, curve.current_A.dtype
    (120, dtype('float64'))
    """

    time_s: np.ndarray
    current_A: np.ndarray
    source: Path | None = None
    columns: tuple[str, str] = ("time (s)", "current (A)")
    units: tuple[str, str] = ("s", "A")
    n_dropped: int = 0
    comments: tuple[str, ...] = field(default=(), repr=False)
    voltage_V: np.ndarray | None = field(default=None, repr=False)
    voltage_column: str | None = None
    notes: tuple[str, ...] = field(default=(), repr=False)

    def __repr__(self) -> str:
        """One line: the source, the points and the time range."""
        source = self.source or "no file"
        if not self.time_s.size:
            return f"LabCurve({source}, 0 points)"
        return (f"LabCurve({source}, {self.time_s.size} points, "
                f"t = {self.time_s[0]:g}..{self.time_s[-1]:g} s)")

    def to_dataframe(self):
        """The curve as a :class:`pandas.DataFrame`: ``time_s``, ``current_A`` (and ``voltage_V``)."""
        import pandas as pd  # lazy: keeps `import condperc` fast

        columns = {"time_s": self.time_s, "current_A": self.current_A}
        if self.voltage_V is not None:
            columns["voltage_V"] = self.voltage_V
        return pd.DataFrame(columns)

    def __post_init__(self):
        try:
            t = np.array(self.time_s, dtype=float)
            i = np.array(self.current_A, dtype=float)
            v = None if self.voltage_V is None else np.array(self.voltage_V, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"{self._name}: times, currents and voltages must be "
                                 "numbers") from None
        if t.ndim != 1 or t.shape != i.shape:
            raise ParameterError(f"{self._name}: time and current must be 1-D arrays of one "
                                 f"length, got shapes {t.shape} and {i.shape}")
        if v is not None and v.shape != t.shape:
            raise ParameterError(f"{self._name}: the voltage must have the shape of the time, "
                                 f"got {v.shape} and {t.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(i))):
            raise ParameterError(f"{self._name}: times and currents must be finite")
        if v is not None and not np.all(np.isfinite(v)):
            raise ParameterError(f"{self._name}: voltages must be finite")
        if t.size < MIN_POINTS:
            raise ParameterError(f"{self._name}: only {t.size} valid points; at least "
                                 f"{MIN_POINTS} are needed")
        if np.any(np.diff(t) <= 0):
            raise ParameterError(f"{self._name}: times must be strictly increasing")
        for a in (t, i, v):
            if a is not None:
                a.flags.writeable = False
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "current_A", i)
        object.__setattr__(self, "voltage_V", v)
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


def _factor(unit: str, si: str, column: str, where: str) -> float:
    """Multiplier from ``unit`` to the SI unit ``si``, or InputFileError."""
    import pint  # lazy: pint takes 0.5 s to import

    ureg = registry()
    text = unit.strip().replace("μ", "u").replace("µ", "u")  # Greek mu, micro sign
    what = {"s": "time", "A": "current", "V": "voltage"}[si]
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
