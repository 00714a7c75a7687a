"""Real instrument files, at library and CLI level: each one either gives the known
scales or says, in one line, what it dropped, assumed or could not do.

Every lab curve here is SYNTHETIC: the model curve of a made-up result folder
with known scales (tau = 90 s per etch-time unit, t0 = 120 s, a = 0.4, 1 %
noise), written the way a Keithley 2450, a LabVIEW script or Excel writes it.
"""

import json

import numpy as np
import pytest
from _lab import model_folder

from condperc import IllPosedFitError, InputFileError, ParameterError, labdata, preset
from condperc.cli.main import main
from condperc.labdata import AssumedUnitWarning, LabDataWarning, read_curve

TAU, T0, A = 90.0, 120.0, 0.4
TRUE = np.array([TAU, T0, A])
N = 200
TIMES = np.linspace(0.0, 1500.0, N)  # s; a step of 1500/199 s
MODEL_BIAS = 0.1  # V, the paper preset's bias_voltage


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A result folder with made-up currents: run k is f(t) (1 + 0.3 q_k), q symmetric
    about 0, so the ensemble mean is exactly f; params.toml is the paper preset at 12 x 12."""
    return model_folder(tmp_path_factory.mktemp("run"), preset("paper", rows=12, cols=12))


@pytest.fixture(scope="module")
def lab(run_dir):
    """The SYNTHETIC curve (times in s, currents in A) that every file below holds."""
    model = labdata.ModelCurve.from_folder(run_dir)
    return labdata.synthetic_curve(model, time_scale_s=TAU, time_offset_s=T0, current_scale=A,
                                   times_s=TIMES, noise_A=0.01 * A * 1e-3, rng=3)


def rows(lab, time_fmt=lambda t: f"{t:.12g}", cur_fmt=lambda i: f"{i:.12g}", sep=","):
    return [f"{time_fmt(t)}{sep}{cur_fmt(i)}" for t, i in zip(lab.time_s, lab.current_A,
                                                             strict=True)]


def write(path, lines, encoding="utf-8"):
    path.write_text("\n".join(lines) + "\n", encoding=encoding)
    return path


def estimates(data):
    return (np.array([data["time_scale_s"], data["time_offset_s"], data["current_scale"]]),
            np.array([data["time_scale_s_err"], data["time_offset_s_err"],
                      data["current_scale_err"]]))


def assert_recovered(result):
    data = result if isinstance(result, dict) else result.to_dict()
    est, err = estimates(data)
    assert np.all(np.abs(est - TRUE) < 3 * err), (est, err)


def compare(capsys, path, run_dir, *args):
    """``condperc compare --json``: exit status, the JSON object (or None), stderr lines."""
    status = main(["compare", str(path), "--run", str(run_dir), "--json", "--no-figures",
                   "--out", str(path.parent / f"out-{path.stem}"), *args])
    captured = capsys.readouterr()
    data = json.loads(captured.out) if captured.out.strip() else None
    return status, data, captured.err.strip().splitlines()


# ----------------------------------------------------------- overflow / no-reading markers

MARKERS = {20: "9.9E37", 41: "+9.91E+37", 77: "-9.9E37", 90: "OVERFLOW", 133: "NaN",
           150: "Inf"}


@pytest.fixture
def overflow_file(tmp_path, lab):
    # A Keithley 2450 export: a preamble, then Time, Current, Voltage; the source meter
    # writes +9.9E37 on an overflow and 9.91E37 where it has no reading.
    lines = ["Keithley 2450 SMU, buffer defbuffer1", "Time (s),Current (A),Voltage (V)"]
    for k, row in enumerate(rows(lab)):
        if k in MARKERS:
            row = row.split(",")[0] + "," + MARKERS[k]
        lines.append(row + ",0.1")
    return write(tmp_path / "keithley.csv", lines)


def test_overflow_markers_dropped_with_one_warning_naming_the_lines(overflow_file):
    with pytest.warns(LabDataWarning) as record:
        curve = read_curve(overflow_file)
    assert len(record) == 1
    msg = str(record[0].message)
    # data row k is on line k + 3 (the preamble and the header come first)
    assert ("dropped 6 rows: 5 with an instrument overflow or no-reading marker such as "
            "9.9E37 or OVERFLOW (lines 23, 44, 80, 93, 153), 1 with a missing or non-finite "
            "value (line 136); 194 points remain") in msg
    assert curve.n_points == N - 6 and curve.n_dropped == 6
    assert np.all(np.abs(curve.current_A) < 1e-3)


def test_overflow_file_fits_the_known_scales(overflow_file, run_dir):
    with pytest.warns(LabDataWarning):
        curve = read_curve(overflow_file)
    assert_recovered(labdata.fit(curve, labdata.ModelCurve.from_folder(run_dir)))


def test_overflow_file_cli_one_warning_line_no_source_line(overflow_file, run_dir, capsys):
    status, data, err = compare(capsys, overflow_file, run_dir)
    assert status == 0
    assert len(err) == 1, err
    assert err[0].startswith(f"condperc compare: warning: {overflow_file}: dropped 6 rows")
    assert "warnings.warn" not in err[0] and "LabDataWarning" not in err[0]
    assert_recovered(data)
    assert data["lab_rows_dropped"] == 6 and data["ok"] is True


# ----------------------------------------------------------- units that are not written

@pytest.fixture
def minutes_file(tmp_path, lab):
    return write(tmp_path / "minutes.csv",
                 ["time,current", *rows(lab, time_fmt=lambda t: f"{t / 60:.12g}")])


def test_minutes_without_unit_warn_and_can_be_given(minutes_file):
    with pytest.warns(AssumedUnitWarning, match="time: no unit in column 'time', assuming s; "
                                                 "give time_unit; current: no unit in column "
                                                 "'current', assuming A; give current_unit"):
        assumed = read_curve(minutes_file)
    np.testing.assert_allclose(assumed.time_s, TIMES / 60, rtol=1e-11)
    given = read_curve(minutes_file, time_unit="min", current_unit="A")  # no warning
    np.testing.assert_allclose(given.time_s, TIMES, rtol=1e-11)  # 1 min = 60 s
    assert given.units == ("min", "A")


def test_minutes_without_unit_cli(minutes_file, run_dir, capsys):
    status, data, err = compare(capsys, minutes_file, run_dir, "--current-unit", "A")
    assert status == 0 and len(err) == 1
    assert err[0].endswith("time: no unit in column 'time', assuming s; give --time-unit")
    # taken as seconds, the curve is 60x too short: tau comes out near 90 / 60 s
    assert data["time_scale_s"] == pytest.approx(TAU / 60, rel=0.05)
    status, data, err = compare(capsys, minutes_file, run_dir, "--time-unit", "min",
                                "--current-unit", "A")
    assert status == 0 and err == []
    assert_recovered(data)


def test_a_unit_that_contradicts_the_header(tmp_path, lab, run_dir, capsys):
    p = write(tmp_path / "s.csv", ["time (s),current (A)", *rows(lab)])
    with pytest.raises(InputFileError, match=r"gives the unit 's', which time_unit 'min'"):
        read_curve(p, time_unit="min")
    np.testing.assert_allclose(read_curve(p, time_unit="s").time_s, lab.time_s, rtol=1e-11)
    status, data, err = compare(capsys, p, run_dir, "--time-unit", "min")
    assert status == 2 and data is None and len(err) == 1
    assert "which --time-unit 'min' contradicts" in err[0]
    with pytest.raises(ParameterError, match="time_unit: 'furlong' is not a time unit"):
        read_curve(p, time_unit="furlong")


# ----------------------------------------------------------- timestamps

def stamp(t, sep=" ", tz=""):
    base = np.datetime64("2024-05-03T14:22:10.000000")
    s = str(base + np.timedelta64(round(t * 1e6), "us"))
    return s.replace("T", sep) + tz


@pytest.mark.parametrize(("name", "fmt", "sep"), [
    ("lab-script", lambda t: stamp(t), ","),              # "2024-05-03 14:22:10.000000"
    ("iso-utc", lambda t: stamp(t, "T", "Z"), ","),       # ISO 8601 with a zone
    ("iso-offset", lambda t: stamp(t, "T", "+02:00"), ";"),
    ("spaces", lambda t: stamp(t), "   "),               # date and time split by a space
])
def test_timestamps_become_seconds_from_the_first_row(tmp_path, lab, name, fmt, sep):
    p = write(tmp_path / f"{name}.txt", [f"Timestamp{sep}Current (A)",
                                         *rows(lab, time_fmt=fmt, sep=sep)])
    curve = read_curve(p)  # no warning: a timestamp needs no unit
    # the times were written to the microsecond: they come back to 1 us
    np.testing.assert_allclose(curve.time_s, np.round(TIMES * 1e6) / 1e6, rtol=0, atol=1e-9)
    assert curve.units == ("s", "A")
    assert "seconds from the earliest, 2024-05-03 14:22:10" in curve.notes[0]


def test_excel_serial_days(tmp_path, lab, run_dir, capsys):
    # 45415.599 is 2024-05-03 14:22:33 in Excel's day count (days since 1899-12-30)
    day0 = 45415.5990
    p = write(tmp_path / "excel.csv", ["Time,Current (A)", *rows(
        lab, time_fmt=lambda t: repr(float(day0 + t / 86400.0)))])
    curve = read_curve(p, time_unit="excel")
    # one day = 86400 s; a double holds 45415.6 to 7e-12 days, 0.6 us
    np.testing.assert_allclose(curve.time_s, TIMES, rtol=0, atol=2e-6)
    assert "2024-05-03 14:22:33" in curve.notes[0]
    # a column named like a date, without a unit, holding Excel dates: read so, and said
    q = write(tmp_path / "excel-date.csv", ["Date,Current (A)", *rows(
        lab, time_fmt=lambda t: repr(float(day0 + t / 86400.0)))])
    with pytest.warns(AssumedUnitWarning, match="read as Excel serial days"):
        auto = read_curve(q)
    np.testing.assert_array_equal(auto.time_s, curve.time_s)
    status, data, err = compare(capsys, p, run_dir, "--time-unit", "excel")
    assert status == 0 and err == []
    assert_recovered(data)


def test_timestamps_cli(tmp_path, lab, run_dir, capsys):
    p = write(tmp_path / "stamps.csv", ["Date/Time,Current (A)", *rows(lab, time_fmt=stamp)])
    status, data, err = compare(capsys, p, run_dir)
    assert status == 0 and err == []
    assert_recovered(data)
    status, data, err = compare(capsys, p, run_dir, "--time-unit", "s")
    assert status == 2 and len(err) == 1 and "holds timestamps; --time-unit does not" in err[0]


def test_timestamps_mixed_with_numbers_or_zones(tmp_path, lab):
    lines = ["Timestamp,Current (A)", *rows(lab, time_fmt=stamp)]
    mixed = [*lines[:10], "12.5,1e-9", *lines[10:]]
    with pytest.raises(InputFileError, match=r"line 11 \(data row 10\): the time column "
                                             r"'Timestamp' holds timestamps"):
        read_curve(write(tmp_path / "mixed.csv", mixed))
    zoned = [*lines[:10], stamp(10000.0, "T", "Z") + ",1e-9", *lines[10:]]
    with pytest.raises(InputFileError, match="mixes timestamps with and without a time zone"):
        read_curve(write(tmp_path / "zoned.csv", zoned))


# ----------------------------------------------------------- header-less files

@pytest.fixture
def bare_file(tmp_path, lab):
    # A LabVIEW "Write To Spreadsheet File": tab-separated numbers, no header; the
    # third column is the voltage (0.5 V)
    return write(tmp_path / "bare.txt", [r + "\t0.5" for r in rows(
        lab, time_fmt=lambda t: f"{t / 60:.12g}", cur_fmt=lambda i: f"{i * 1e9:.12g}",
        sep="\t")])


def test_headerless_with_columns(bare_file):
    with pytest.raises(InputFileError, match=r"no header line naming the columns .* say what "
                                             r"the columns are with columns"):
        read_curve(bare_file)
    curve = read_curve(bare_file, columns="time,current,voltage", time_unit="min",
                       current_unit="nA", voltage_unit="V")
    np.testing.assert_allclose(curve.time_s, TIMES, rtol=1e-11)
    assert curve.voltage_V is not None and np.all(curve.voltage_V == 0.5)
    with pytest.warns(AssumedUnitWarning, match="time: no unit in column 'time', assuming s"):
        read_curve(bare_file, columns=("time", "current", "-"), current_unit="nA")
    for bad, message in (("time,voltage", "must name a time and a current column"),
                         ("time,current,ohms", "unknown column 'ohms'"),
                         ("time,time,current", "time given twice")):
        with pytest.raises(ParameterError, match=message):
            read_curve(bare_file, columns=bad)


def test_headerless_cli(bare_file, run_dir, capsys):
    status, data, err = compare(capsys, bare_file, run_dir)
    assert status == 2 and data is None and len(err) == 1
    assert "say what the columns are with --columns" in err[0]
    status, data, err = compare(capsys, bare_file, run_dir, "--columns", "time,current",
                                "--time-unit", "min", "--current-unit", "nA")
    assert status == 0 and err == []
    assert_recovered(data)
    # a file with a header is not header-less
    p = write(bare_file.parent / "head.csv", ["time (s),current (A)", *rows(
        labdata.LabCurve(TIMES, np.ones(N)))])
    status, data, err = compare(capsys, p, run_dir, "--columns", "time,current")
    assert status == 2 and "--columns is for files without a header" in err[0]


# ----------------------------------------------------------- characters and encodings

@pytest.mark.parametrize("mu", ["\u00b5", "\u03bc"], ids=["micro sign", "Greek mu"])
def test_micro_sign_and_greek_mu(tmp_path, lab, run_dir, capsys, mu):
    p = write(tmp_path / "mu.csv", [f"time (s),current ({mu}A)",
                                    *rows(lab, cur_fmt=lambda i: f"{i * 1e6:.12g}")])
    np.testing.assert_allclose(read_curve(p).current_A, lab.current_A, rtol=1e-11)
    status, data, err = compare(capsys, p, run_dir)
    assert status == 0 and err == []
    assert_recovered(data)


@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-le", "utf-16-be"])
def test_utf16(tmp_path, lab, run_dir, capsys, encoding):
    # Excel's "Unicode text": UTF-16 with a byte-order mark ("utf-16"), or without
    p = write(tmp_path / "u16.txt", ["Time (s)\tCurrent (\u00b5A)",
                                     *rows(lab, cur_fmt=lambda i: f"{i * 1e6:.12g}", sep="\t")],
              encoding=encoding)
    assert p.read_bytes()[:2] in ((b"\xff\xfe", b"\xfe\xff") if encoding == "utf-16"
                                  else (b"T\x00", b"\x00T"))
    np.testing.assert_allclose(read_curve(p).current_A, lab.current_A, rtol=1e-11)
    status, data, err = compare(capsys, p, run_dir)
    assert status == 0 and err == []
    assert_recovered(data)


@pytest.mark.parametrize("sep", [";", "\t"], ids=["semicolon", "tab"])
def test_decimal_commas(tmp_path, lab, run_dir, capsys, sep):
    def comma(x):
        return f"{x:.12g}".replace(".", ",")

    p = write(tmp_path / "de.csv", [f"Zeit (s){sep}Strom (nA)", *rows(
        lab, time_fmt=comma, cur_fmt=lambda i: comma(i * 1e9), sep=sep)])
    curve = read_curve(p, time_col="Zeit", current_col="Strom")
    np.testing.assert_allclose(curve.time_s, lab.time_s, rtol=1e-11)
    np.testing.assert_allclose(curve.current_A, lab.current_A, rtol=1e-11)
    status, data, err = compare(capsys, p, run_dir, "--time-col", "Zeit", "--current-col",
                                "Strom")
    assert status == 0 and err == []
    assert_recovered(data)


# ----------------------------------------------------------- messages name the option

def test_bad_column_names_the_keyword_or_the_flag(tmp_path, lab, run_dir, capsys):
    p = write(tmp_path / "odd.csv", ["clock (s),I_smu (A)", *rows(lab)])
    with pytest.raises(InputFileError, match=r"choose them with time_col and current_col$"):
        read_curve(p)
    with pytest.raises(InputFileError, match="no column named 'I_x' for current_col"):
        read_curve(p, time_col="clock", current_col="I_x")
    with pytest.raises(InputFileError, match="current_col=7 is out of range"):
        read_curve(p, time_col="clock", current_col=7)
    status, _, err = compare(capsys, p, run_dir)
    assert status == 2 and err[0].endswith("choose them with --time-col and --current-col")
    status, _, err = compare(capsys, p, run_dir, "--time-col", "clock", "--current-col", "I_x")
    assert status == 2 and "no column named 'I_x' for --current-col" in err[0]


# ----------------------------------------------------------- fits that are no result

@pytest.mark.slow
def test_a_fit_that_explains_nothing_fails_with_exit_3(tmp_path, run_dir, capsys, full_figures):
    # a current that rises and falls back (sin^2 over the recording): no monotone
    # model curve follows it; the best fit explains a quarter of the variance
    bump = 4e-4 * np.sin(np.pi * TIMES / TIMES[-1]) ** 2
    noise = 4e-6 * np.random.default_rng(1).standard_normal(N)
    p = write(tmp_path / "bump.csv", ["time (s),current (A)", *rows(
        labdata.LabCurve(TIMES, bump + noise))])
    model = labdata.ModelCurve.from_folder(run_dir)
    with pytest.raises(labdata.PoorFitError, match=r"the fit failed: R\^2 = .* < 0\.5") as info:
        labdata.fit(read_curve(p), model)
    assert not info.value.result.ok and info.value.result.r_squared < 0.5
    kept = labdata.fit(read_curve(p), model, check=False)
    assert kept.failure == info.value.result.failure
    out = tmp_path / "out"
    status = main(["compare", str(p), "--run", str(run_dir), "--out", str(out)])
    captured = capsys.readouterr()
    assert status == 3 and captured.out == ""
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("condperc compare: fit failed: R^2 = ")
    assert "not a result" in err[0]
    # the figures and the record are there for inspection, and say it failed
    assert (out / "overlay.png").stat().st_size > 20_000
    record = json.loads((out / "compare.json").read_text())
    assert record["ok"] is False and record["failure"].startswith("R^2 = ")
    # a wrong etch rate (tau held at 10x its value) on this curve fails too
    status = main(["compare", str(p), "--run", str(run_dir), "--etch-rate",
                   repr(50.0 / (10 * TAU)), "--json", "--out", str(out)])
    captured = capsys.readouterr()
    assert status == 3 and json.loads(captured.out)["ok"] is False


def test_a_relative_error_above_one_fails():
    # the rule itself: tau = 90 +- 100 s is not determined (100 / 90 = 1.11 > 1); t0's
    # relative error does not count (it depends on where the clock started)
    from condperc.labdata._fit import _failure

    free = np.ones(3, dtype=bool)
    x = np.array([90.0, 0.5, 0.4])
    assert _failure(0.9, x, np.array([10.0, 50.0, 0.1]), free) is None
    assert _failure(0.9, x, np.array([100.0, 1.0, 0.1]), free) == (
        "tau = 90 ± 1e+02 (relative error 1.11 > 1), not determined by the data")
    assert "a = 0.4" in _failure(0.9, x, np.array([1.0, 1.0, 0.5]), free)
    assert _failure(0.9, x, np.array([100.0, 1.0, 0.1]), np.array([False, True, True])) is None
    assert _failure(0.49, x, np.zeros(3), free).startswith("R^2 = 0.49 < 0.5")


# ----------------------------------------------------------- conductance G = I/V

def conductance_lab(run_dir, volts):
    """Lab current a G_model V_lab: the conductance of N = A arrays in parallel at V_lab."""
    model = labdata.ModelCurve.from_folder(run_dir)
    g = labdata.synthetic_curve(model, time_scale_s=TAU, time_offset_s=T0, current_scale=A,
                                times_s=TIMES, noise_A=0.01 * A * 1e-3, rng=5)
    return g.current_A / MODEL_BIAS * volts  # G = I_model / V_model


def test_conductance_fit_recovers_the_scales_with_a_varying_bias(tmp_path, run_dir, capsys):
    # the bias is stepped from 0.5 V to 0.2 V half-way: a current fit cannot follow
    # that, the conductance fit does not see it
    volts = np.where(TIMES < 800, 0.5, 0.2)
    cur = conductance_lab(run_dir, volts)
    p = write(tmp_path / "g.csv", ["Time (s),Current (A),Voltage (V)", *(
        f"{t:.12g},{i:.12g},{v:g}" for t, i, v in zip(TIMES, cur, volts, strict=True))])
    model = labdata.ModelCurve.from_folder(run_dir)
    curve = read_curve(p, voltage_col="auto")
    np.testing.assert_array_equal(curve.voltage_V, volts)
    result = labdata.fit(curve, model, quantity="conductance")
    assert_recovered(result)
    assert result.quantity == "conductance" and result.parallel_arrays == result.current_scale
    status, data, err = compare(capsys, p, run_dir, "--quantity", "conductance")
    assert status == 0 and err == []
    assert_recovered(data)
    assert data["quantity"] == "conductance" and data["lab_bias_V"] == pytest.approx(0.5)
    main(["compare", str(p), "--run", str(run_dir), "--quantity", "conductance",
          "--no-figures", "--out", str(tmp_path / "t")])
    out = capsys.readouterr().out
    assert ("note: conductance: G = I / V (column 'Voltage (V)'), compared as G x 0.1 V "
            "(the model's bias)") in out
    assert "G_lab(t) = a * G_model((t - t0) / tau), G = I/V" in out
    assert "the sample conducts like about 0.4 12 x 12 arrays in parallel" in out


def test_conductance_with_bias_and_parallel_arrays(tmp_path, run_dir, capsys):
    # a constant 2 V on a file without a voltage column: G = I / 2 V
    cur = conductance_lab(run_dir, 2.0)
    p = write(tmp_path / "i.csv", ["time (s),current (A)", *(
        f"{t:.12g},{i:.12g}" for t, i in zip(TIMES, cur, strict=True))])
    status, data, err = compare(capsys, p, run_dir, "--quantity", "conductance", "--bias",
                                "2 V")
    assert status == 0 and err == []
    assert_recovered(data)
    # the current fit at the model's 0.1 V finds a = 0.4 x 2 V / 0.1 V = 8; with the
    # bias known that is again 0.4 arrays' worth of conductance
    status, data, err = compare(capsys, p, run_dir, "--bias", "2")
    assert status == 0
    assert data["current_scale"] == pytest.approx(A * 2.0 / MODEL_BIAS, rel=0.02)
    assert data["parallel_arrays"] == pytest.approx(data["current_scale"] * MODEL_BIAS / 2.0,
                                                    rel=1e-12)
    main(["compare", str(p), "--run", str(run_dir), "--bias", "2", "--no-figures",
          "--out", str(tmp_path / "t")])
    out = capsys.readouterr().out
    assert "12 x 12 arrays in parallel" in out and "at 2 V (model 0.1 V)" in out
    status, data, err = compare(capsys, p, run_dir, "--quantity", "conductance")
    assert status == 2 and "no voltage column" in err[0]


def test_conductance_needs_a_voltage(run_dir, lab):
    model = labdata.ModelCurve.from_folder(run_dir)
    with pytest.raises(IllPosedFitError, match="needs the voltage"):
        labdata.fit(lab, model, quantity="conductance")
    zero = labdata.LabCurve(lab.time_s, lab.current_A, voltage_V=np.zeros(N))
    with pytest.raises(IllPosedFitError, match="the voltage is 0 at 200 points"):
        labdata.fit(zero, model, quantity="conductance")
