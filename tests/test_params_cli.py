"""``condperc params``: every parameter listed, derived lengths from the analytic formulas."""

import dataclasses
import math
import re

import pytest

import condperc as cp
from condperc.cli.main import main


def snap_in_length(radius, wall_gap, youngs_modulus, hamaker):
    """L*^4 = 3 E I g_s^3.5 / (5 C), I = pi R^4 / 4, C = A sqrt(R) / 16, g_s = 5 d / 7
    (docs/model.md, "Two analytic results"), written out here independently of condperc.physics."""
    second_moment = math.pi * radius**4 / 4
    c = hamaker * math.sqrt(radius) / 16
    return (3 * youngs_modulus * second_moment * (5 * wall_gap / 7) ** 3.5 / (5 * c)) ** 0.25


def lattice_length(radius, wall_gap, youngs_modulus, hamaker):
    """L_lat^4 = 3 E I d^3.5 / (10 C) (docs/model.md)."""
    second_moment = math.pi * radius**4 / 4
    c = hamaker * math.sqrt(radius) / 16
    return (3 * youngs_modulus * second_moment * wall_gap**3.5 / (10 * c)) ** 0.25


def run(capsys, *argv):
    status = main(["params", *argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err.strip()


def test_every_parameter_is_listed_with_unit_range_and_meaning(capsys):
    status, out, err = run(capsys)
    assert status == 0 and err == ""
    lines = {ln.split()[0]: ln for ln in out.splitlines() if ln and not ln.startswith(" ")}
    for f in dataclasses.fields(cp.Params):
        assert f.name in lines, f.name
        assert f.metadata["doc"][:40] in lines[f.name]
    # values in SI with a prefix, in the paper preset (docs/model.md)
    assert re.search(r"^radius\s+20 nm\s+m\s+\[1e-10, 1e-05\] m\s+wire radius R", out, re.M)
    assert re.search(r"^youngs_modulus\s+78 MPa\s+Pa", out, re.M)
    assert re.search(r"^hamaker\s+1e-20 J\s+J", out, re.M)
    # etch times carry their unit: 13 t x 50 nm per t = 650 nm
    assert re.search(r"^t_max\s+13 t = 650 nm\s+t\s", out, re.M)
    assert re.search(r"^etch_rate\s+0 \(unset\)\s+m/s", out, re.M)


def test_derived_lengths_and_when_the_etch_reaches_them(capsys):
    _, out, _ = run(capsys)
    p = cp.preset("paper")
    lstar = snap_in_length(p.radius, p.wall_gap, p.youngs_modulus, p.hamaker)
    llat = lattice_length(p.radius, p.wall_gap, p.youngs_modulus, p.hamaker)
    assert f"{lstar * 1e9:.4g} nm" == "212.8 nm"  # docs/model.md: 213 nm
    # the longest wire is exposed by v0 t, the shortest by 0.85 v0 t
    assert (f"L* (pair snap-in)            212.8 nm: longest wire at t = "
            f"{lstar / 50e-9:.4g}, shortest at t = {lstar / (0.85 * 50e-9):.4g}") in out
    assert (f"L_lat (lattice instability)  {llat * 1e9:.4g} nm: longest wire at t = "
            f"{llat / 50e-9:.4g}") in out
    assert "no etch_rate, so no seconds" in out


def test_etch_rate_puts_seconds_beside_t(capsys):
    # 50 nm per t at 0.5 nm/s: 1 t = 100 s, so L* at t = 4.255 is 425.5 s
    status, out, _ = run(capsys, "--set", "etch_rate=0.5 nm/s")
    assert status == 0
    assert re.search(r"^etch_rate\s+0.5 nm/s\s+m/s", out, re.M)
    assert "1 t = v0 = 50 nm of exposed wire" in out and "= 100 s at 0.5 nm/s" in out
    assert "longest wire at t = 4.255 (425.5 s)" in out
    assert "t_max = 1300 s" in out  # 13 t x 100 s
    assert cp.preset("paper", etch_rate="0.5 nm/s").etch_rate == pytest.approx(5e-10,
                                                                               rel=1e-15)


def test_gold_preset_same_onset_time_other_length(capsys):
    # E = 78 GPa, A = 2.5e-19 J: L* = 535 nm (docs/model.md); v0 is matched so that the
    # longest wire reaches it at the same t as in the paper preset
    _, out, _ = run(capsys, "--preset", "gold")
    g = cp.preset("gold")
    lstar = snap_in_length(g.radius, g.wall_gap, g.youngs_modulus, g.hamaker)
    assert f"{lstar * 1e9:.4g}" == "535.1"
    assert f"L* (pair snap-in)            535.1 nm: longest wire at t = {lstar / g.v0:.4g}" in out
    assert f"{lstar / g.v0:.4g}" == "4.255"


def test_toml_round_trip(capsys, tmp_path):
    status, out, _ = run(capsys, "--preset", "gold", "--set", "rows=7", "--set",
                         "etch_rate=2 nm/s", "--toml")
    assert status == 0 and out.startswith("# condperc parameters")
    path = tmp_path / "p.toml"
    path.write_text(out)
    assert cp.load_params(path) == cp.preset("gold", rows=7, etch_rate="2 nm/s")


@pytest.mark.parametrize(("argv", "message"), [
    (["--set", "bogus=1"], "'bogus': unknown parameter"),
    (["--set", "etch_rate=-1 nm/s"], "etch_rate: must lie in [0, 1] m/s"),
    (["--set", "etch_rate=3 nm"], "etch_rate: '3 nm' has the wrong dimension"),
    (["--preset", "nope"], "unknown preset 'nope'"),
])
def test_bad_parameters_exit_2_in_one_line(capsys, argv, message):
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == ""
    assert len(err.splitlines()) == 1 and message in err, err
