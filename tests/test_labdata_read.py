"""Reading measured I–t curves: formats, units, repairs and every bad-input case."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from condperc import InputFileError, ParameterError, labdata
from condperc.labdata import LabCurve, LabDataWarning, read_curve

# Six points, times 0..5 and currents 0, 2, 4, ... in the file's own units.
T = np.arange(6.0)
CUR = 2.0 * T


def write(tmp_path, text, name="curve.csv"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def table(header, sep=",", rows=None):
    rows = rows if rows is not None else [(t, i) for t, i in zip(T, CUR, strict=True)]
    return header + "\n" + "".join(f"{t}{sep}{i}\n" for t, i in rows)


# Unit factors are the SI definitions: 1 min = 60 s, 1 h = 3600 s, 1 ms = 1e-3 s;
# 1 nA = 1e-9 A, 1 uA = 1 µA = 1e-6 A, 1 pA = 1e-12 A, 1 mA = 1e-3 A.
@pytest.mark.parametrize(("header", "sep", "tf", "cf"), [
    ("time (s),current (A)", ",", 1.0, 1.0),
    ("t [min],I [uA]", ",", 60.0, 1e-6),
    ("time (s)\tcurrent (nA)", "\t", 1.0, 1e-9),
    ("Time (ms)   Current (nA)", "   ", 1e-3, 1e-9),
    ("time [h] I (µA)", " ", 3600.0, 1e-6),
    ("Time (s);Current (A)", ";", 1.0, 1.0),
    ("Time / s,Current / pA", ",", 1.0, 1e-12),
    ("Relative Time (s),Current (mA)", ",", 1.0, 1e-3),
    ("t [min],I [μA]", ",", 60.0, 1e-6),  # Greek mu rather than the micro sign
])
def test_units_and_delimiters(tmp_path, header, sep, tf, cf):
    curve = read_curve(write(tmp_path, table(header, sep)))
    np.testing.assert_allclose(curve.time_s, T * tf, rtol=1e-14)
    np.testing.assert_allclose(curve.current_A, CUR * cf, rtol=1e-14)
    assert curve.n_dropped == 0
    assert curve.n_points == 6


def test_keithley_style_export_with_preamble_and_no_units(tmp_path):
    # A source-meter export: metadata lines, then Time, Current, Voltage in SI
    # (no units in the header: seconds and amperes by the documented default).
    text = ("Keithley 2400 export\nSource: 0.1 V\n"
            "Time,Current,Voltage\n" + "".join(f"{t:g},{i:g},0.1\n" for t, i in zip(T, CUR,
                                                                                   strict=True)))
    with pytest.warns(labdata.AssumedUnitWarning) as record:
        curve = read_curve(write(tmp_path, text))
    assert len(record) == 1  # one line for both columns
    assert str(record[0].message).endswith(
        "time: no unit in column 'Time', assuming s; give time_unit; "
        "current: no unit in column 'Current', assuming A; give current_unit")
    np.testing.assert_array_equal(curve.time_s, T)
    np.testing.assert_array_equal(curve.current_A, CUR)
    assert curve.columns == ("Time", "Current") and curve.units == ("s", "A")
    # saying the units silences the warning (filterwarnings=error) and keeps the values
    again = read_curve(write(tmp_path, text), time_unit="s", current_unit="A")
    np.testing.assert_array_equal(again.time_s, T)


def test_units_row_under_the_header(tmp_path):
    # "Time, Current, Voltage" and then a row of units, as some exports write them
    text = "Time,Current,Voltage\nmin,[nA],V\n" + "".join(
        f"{t:g},{i:g},0.1\n" for t, i in zip(T, CUR, strict=True))
    curve = read_curve(write(tmp_path, text))
    np.testing.assert_allclose(curve.time_s, 60 * T, rtol=1e-15)
    np.testing.assert_allclose(curve.current_A, 1e-9 * CUR, rtol=1e-14)
    assert curve.units == ("min", "nA")
    clash = "Time (s),Current,Voltage\nmin,nA,V\n" + "".join(f"{t:g},1,0.1\n" for t in T)
    with pytest.raises(InputFileError, match="a unit in its name and another, 'min', below"):
        read_curve(write(tmp_path, clash, "clash.csv"))


def test_comment_lines_and_synthetic_flag(tmp_path):
    text = ("# SYNTHETIC test curve\n% matlab-style comment\n; ini-style comment\n"
            + table("time (s), current (A)") + "# trailing comment\n")
    curve = read_curve(write(tmp_path, text))
    assert curve.comments == ("SYNTHETIC test curve", "matlab-style comment",
                              "ini-style comment", "trailing comment")
    assert curve.is_synthetic
    np.testing.assert_array_equal(curve.current_A, CUR)


def test_header_in_the_last_comment_line(tmp_path):
    # numpy.savetxt(header=...) writes the header as a "# " comment line
    p = tmp_path / "saved.txt"
    np.savetxt(p, np.column_stack([T, CUR]), header="run 7\ntime (min)  current (nA)")
    curve = read_curve(p)
    np.testing.assert_allclose(curve.time_s, 60 * T, rtol=1e-15)
    np.testing.assert_allclose(curve.current_A, 1e-9 * CUR, rtol=1e-14)
    assert curve.comments == ("run 7", "time (min)  current (nA)")


def test_decimal_comma_with_semicolons(tmp_path):
    text = "Zeit (s);Current (nA)\n" + "".join(
        f"{t:g},5;{i:g},25\n" for t, i in zip(T, CUR, strict=True))
    curve = read_curve(write(tmp_path, text), time_col="Zeit")
    np.testing.assert_allclose(curve.time_s, T + 0.5, rtol=1e-15)
    np.testing.assert_allclose(curve.current_A, (CUR + 0.25) * 1e-9, rtol=1e-14)


def test_column_overrides_by_name_and_index(tmp_path):
    text = "elapsed (min),I_smu (nA),Current (A)\n" + "".join(
        f"{t:g},{i:g},{-i:g}\n" for t, i in zip(T, CUR, strict=True))
    p = write(tmp_path, text)
    auto = read_curve(p)  # "elapsed" and "Current" are known names
    np.testing.assert_array_equal(auto.current_A, -CUR)
    chosen = read_curve(p, current_col="I_smu")
    np.testing.assert_allclose(chosen.current_A, CUR * 1e-9, rtol=1e-14)
    assert chosen.columns == ("elapsed (min)", "I_smu (nA)")
    by_index = read_curve(p, time_col=0, current_col=1)
    np.testing.assert_array_equal(by_index.current_A, chosen.current_A)
    with pytest.raises(InputFileError, match="no column named 'I_x'"):
        read_curve(p, current_col="I_x")
    with pytest.raises(InputFileError, match="out of range"):
        read_curve(p, current_col=7)


def test_unsorted_duplicated_nan_rows_sorted_and_dropped_with_one_warning(tmp_path):
    rows = [(3, 6), (0, 0), (1, 2), (1, 2), (2, "nan"), (2, 4), (5, 10), (4, 8), (6, ""),
            (7, 14)]
    text = "time (s),current (A)\n" + "".join(f"{t},{i}\n" for t, i in rows)
    with pytest.warns(LabDataWarning) as record:
        curve = read_curve(write(tmp_path, text))
    assert len(record) == 1
    msg = str(record[0].message)
    # 2 non-finite rows ("nan" and the empty cell), 1 repeated time (t = 1);
    # descents in the file order: 3 -> 0 and 5 -> 4 (the NaN rows are gone first).
    assert ("dropped 3 rows: 2 with a missing or non-finite value (lines 6, 10), "
            "1 repeating an earlier time (line 5)") in msg
    assert "2 were earlier than the row before them" in msg
    assert curve.n_dropped == 3
    np.testing.assert_array_equal(curve.time_s, [0, 1, 2, 3, 4, 5, 7])
    np.testing.assert_array_equal(curve.current_A, [0, 2, 4, 6, 8, 10, 14])


def test_clean_file_warns_nothing(tmp_path):
    # filterwarnings=error in pyproject: any warning here would fail the test
    curve = read_curve(write(tmp_path, table("time (s),current (A)")))
    assert curve.n_dropped == 0


def test_write_curve_round_trip(tmp_path):
    curve = LabCurve(T * 60.0, CUR * 1e-9, comments=("SYNTHETIC round trip",))
    p = labdata.write_curve(curve, tmp_path / "c.tsv", time_unit="min", current_unit="nA",
                            delimiter="\t")
    text = p.read_text()
    assert text.startswith("# SYNTHETIC round trip\ntime (min)\tcurrent (nA)\n0\t0\n")
    back = read_curve(p)
    np.testing.assert_allclose(back.time_s, curve.time_s, rtol=1e-12)
    np.testing.assert_allclose(back.current_A, curve.current_A, rtol=1e-12)
    assert back.units == ("min", "nA") and back.is_synthetic


def test_labcurve_from_arrays_is_validated():
    with pytest.raises(ParameterError, match="strictly increasing"):
        LabCurve([0, 1, 1, 2, 3], [0, 1, 2, 3, 4])
    with pytest.raises(ParameterError, match="at least 5"):
        LabCurve([0, 1, 2], [0, 1, 2])
    with pytest.raises(ParameterError, match="finite"):
        LabCurve([0, 1, 2, 3, 4], [0, 1, np.nan, 3, 4])
    with pytest.raises(ParameterError, match="one length"):
        LabCurve([0, 1, 2, 3, 4], [0, 1, 2])


def test_labcurve_is_frozen_and_read_only():
    curve = LabCurve(T, CUR)
    # arrays inside: equality is identity (an element-wise == would be ambiguous)
    assert curve == curve and curve != LabCurve(T, CUR) and {curve: 1}[curve] == 1
    with pytest.raises(ValueError, match="read-only"):
        curve.time_s[0] = 1.0
    with pytest.raises(AttributeError):
        curve.n_dropped = 3


# ---------------------------------------------------------------- bad input

BAD = {
    "no current column": ("time (s),voltage (V)\n" + "".join(f"{t:g},0.1\n" for t in T),
                          "no current column"),
    "non-numeric cell": ("# header comment\ntime (s),current (A)\n0,0\n1,2\n2,abc\n3,6\n4,8\n",
                         r"line 5 \(data row 3\): non-numeric current cell 'abc'"),
    "unknown unit": (table("time (s),current (bogons)"), "unknown unit 'bogons'"),
    "wrong dimension current": (table("time (s),current (V)"),
                                "unit 'V', which is not a current"),
    "wrong dimension time": (table("time (m),current (A)"), "unit 'm', which is not a time"),
    "empty file": ("", "empty file"),
    "only comments": ("# nothing here\n# nor here\n", "empty file"),
    "too few points": (table("time (s),current (A)", rows=[(0, 0), (1, 1), (2, 2), (3, 3)]),
                       "only 4 valid points; at least 5 are needed"),
    "header without data": ("time (s),current (A)\n", "no data rows below the header"),
    "no header": (table("0,0")[2:], "no header line naming the columns"),
    "ambiguous current": ("time (s),I (A),Current (A)\n" + "".join(
        f"{t:g},1,1\n" for t in T), "several columns look like the current column"),
    "short row": ("time (s),current (A)\n0,0\n1\n2,2\n3,3\n4,4\n5,5\n", "line 3 has 1 fields"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_raises_one_line(tmp_path, case):
    text, pattern = BAD[case]
    with pytest.raises(InputFileError, match=pattern) as info:
        read_curve(write(tmp_path, text))
    assert "\n" not in str(info.value)


def test_too_few_after_dropping_nan(tmp_path):
    rows = [(0, 0), (1, "nan"), (2, 2), (3, "nan"), (4, 4), (5, 5)]
    with pytest.raises(InputFileError, match="only 4 valid points after dropping 2 rows; at "
                       "least 5"):
        read_curve(write(tmp_path, table("time (s),current (A)", rows=rows)))


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(InputFileError, match="no such file"):
        read_curve(tmp_path / "absent.csv")
    with pytest.raises(InputFileError, match="is a folder"):
        read_curve(tmp_path)


def test_binary_file(tmp_path):
    p = tmp_path / "x.csv"
    p.write_bytes(b"\x89PNG\x00\x00")
    with pytest.raises(InputFileError, match="not a text file"):
        read_curve(p)


def test_latin1_file_with_micro_sign(tmp_path):
    # Windows instrument software writes Latin-1; 0xB5 is the micro sign there.
    p = tmp_path / "x.csv"
    p.write_bytes(table("time (s),current (\xb5A)").encode("latin-1"))
    np.testing.assert_allclose(read_curve(p).current_A, CUR * 1e-6, rtol=1e-14)


# ---------------------------------------------------------------- round trip (property)

UNITS_T = {"s": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0}
UNITS_I = {"A": 1.0, "mA": 1e-3, "uA": 1e-6, "nA": 1e-9, "pA": 1e-12}


@settings(max_examples=40, deadline=None)
@given(steps=st.lists(st.floats(1e-3, 1e3), min_size=5, max_size=40),
       currents=st.lists(st.floats(-1e-2, 1e-2, allow_subnormal=False), min_size=40,
                         max_size=40),
       time_unit=st.sampled_from(sorted(UNITS_T)), current_unit=st.sampled_from(sorted(UNITS_I)),
       delimiter=st.sampled_from([",", "\t", ";", " "]))
def test_write_read_round_trip(tmp_path_factory, steps, currents, time_unit, current_unit,
                               delimiter):
    # write_curve prints 12 significant digits, so values come back to 1e-11
    # relative (times are cumulative sums of positive steps: strictly increasing).
    t = np.cumsum(steps)
    i = np.asarray(currents[: t.size])
    curve = LabCurve(t, i, comments=("property test",))
    path = labdata.write_curve(curve, tmp_path_factory.mktemp("rt") / "c.txt",
                               time_unit=time_unit, current_unit=current_unit,
                               delimiter=delimiter)
    back = read_curve(path)
    np.testing.assert_allclose(back.time_s, t, rtol=1e-11)
    np.testing.assert_allclose(back.current_A, i, rtol=1e-11, atol=1e-300)
    assert back.units == (time_unit, current_unit) and back.n_dropped == 0
