"""Parameters, presets, units and TOML files."""

import dataclasses
import math

import pytest

import condperc as cp
from condperc import physics


def test_paper_preset_is_the_paper_as_printed():
    # Silverberg 2008: R = 20 nm, d = 10 nm, A = 1e-20 J, E = 7.8e7 Pa (as printed),
    # 15 % spread, t = 1..13, rigid boundary, D0 = 0.165 nm (Israelachvili cut-off).
    p = cp.preset("paper")
    assert (p.radius, p.wall_gap, p.hamaker, p.youngs_modulus) == (20e-9, 10e-9, 1e-20, 7.8e7)
    assert (p.length_spread, p.t_max, p.boundary, p.contact_distance) == (0.15, 13.0, "rigid",
                                                                          0.165e-9)
    assert (p.rows, p.cols) == (20, 20)
    assert p.pitch == pytest.approx(50e-9)


def test_paper_v0_puts_onset_in_the_etch():
    # v0 = 50 nm: the longest wire reaches L* = 213 nm at t = 4.26, the shortest
    # (s = 0.85) at t = 5.01 (PAPER_V0's documentation).
    p = cp.preset("paper")
    assert p.pair_snap_in_length / p.v0 == pytest.approx(4.255, abs=1e-3)
    assert p.pair_snap_in_length / (0.85 * p.v0) == pytest.approx(5.006, abs=1e-3)


@pytest.mark.parametrize("material", ["Au", "Ag", "Ni", "Co", "nickel"])
def test_material_presets_keep_the_dimensionless_schedule(material):
    # The clumping depends on lambda = C L^4 / (E I g0^3.5) alone (docs/model.md), so a
    # material preset matched to the paper's onset has the same lambda at every t.
    paper = cp.preset("paper")
    mat = cp.preset("gold", material=material)
    for t in (1.0, 5.0, 13.0):
        lam_paper = physics.dimensionless_group(paper.v0 * t, paper.radius, paper.wall_gap,
                                                paper.youngs_modulus, paper.hamaker)
        lam_mat = physics.dimensionless_group(mat.v0 * t, mat.radius, mat.wall_gap,
                                              mat.youngs_modulus, mat.hamaker)
        assert lam_mat == pytest.approx(lam_paper, rel=1e-12)


def test_gold_preset_values():
    # E = 78 GPa, A = 2.5e-19 J (Biggs & Mulvaney 1994); L* = 535 nm (docs/model.md),
    # so v0 = 50 nm * 535 / 213 = 125.7 nm per unit.
    g = cp.preset("gold")
    assert (g.youngs_modulus, g.hamaker, g.material) == (78e9, 2.5e-19, "Au")
    assert g.pair_snap_in_length == pytest.approx(535e-9, rel=2e-3)
    assert g.v0 == pytest.approx(50e-9 * 535.08 / 212.77, rel=1e-3)


def test_overrides_with_units():
    p = cp.preset("paper", radius="35 nm", youngs_modulus="78 GPa", hamaker="2.5e-19 J",
                  contact_resistance="1.5 kohm", bias_voltage="100 mV", rows="30")
    assert p.radius == 35e-9
    assert p.youngs_modulus == 78e9
    assert p.hamaker == 2.5e-19
    assert p.contact_resistance == 1500.0
    assert p.bias_voltage == pytest.approx(0.1)
    assert p.rows == 30


def test_explicit_v0_is_kept_by_material_presets():
    assert cp.preset("gold", v0="80 nm").v0 == pytest.approx(80e-9)


def test_replace_validates():
    p = cp.preset("paper")
    assert p.replace(rows=7).rows == 7
    with pytest.raises(cp.ParameterError, match="rows"):
        dataclasses.replace(p, rows=0)
    with pytest.raises(cp.ParameterError, match="radius"):
        p.replace(radius="-3 nm")


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"rowz": 3}, r"'rowz': unknown parameter"),
        ({"rows": "ten"}, r"rows: expected an integer"),
        ({"rows": 2.5}, r"rows: expected an integer"),
        ({"rows": True}, r"rows: expected an integer"),
        ({"radius": "20 GPa"}, r"radius: .* wrong dimension, expected a quantity in m"),
        ({"youngs_modulus": "78 nm"}, r"youngs_modulus: .* wrong dimension"),
        ({"radius": "20 furlongs per fortnight"}, r"radius: "),
        ({"radius": "twenty nm"}, r"radius: cannot parse"),
        ({"radius": float("nan")}, r"radius: must be finite"),
        ({"hamaker": math.inf}, r"hamaker: must be finite"),
        ({"length_spread": 1.0}, r"length_spread: must lie in \[0, 1\)"),
        ({"length_spread": -0.1}, r"length_spread: must lie in"),
        ({"wall_gap": 0}, r"wall_gap: must lie in \[1e-10, "),
        ({"boundary": "sticky"}, r"boundary: must be one of rigid, free, periodic"),
        ({"bending": 3}, r"bending: expected text"),
        ({"contact_distance": "20 nm"}, r"contact_distance: must be smaller than wall_gap"),
        ({"dt": 20}, r"dt: must not exceed t_max"),
        ({"contact_time_resolution": 0.05}, r"contact_time_resolution: must be 0 .* smaller "
                                            r"than dt \(0.05\)"),
        ({"contact_time_resolution": -1e-3}, r"contact_time_resolution: must lie in \[0, "),
        ({"bias_voltage": 0}, r"bias_voltage: must be non-zero"),
        ({"wire_resistance": "maybe"}, r"wire_resistance: expected true or false"),
        ({"radius": [1, 2]}, r"radius: expected a number"),
    ],
)
def test_bad_parameters_name_the_key(overrides, message):
    with pytest.raises(cp.ParameterError, match=message) as info:
        cp.preset("paper", **overrides)
    assert "\n" not in str(info.value)
    assert isinstance(info.value, cp.CondpercError)
    assert isinstance(info.value, ValueError)


def test_unknown_preset_and_material():
    with pytest.raises(cp.ParameterError, match="preset: unknown preset 'steel'"):
        cp.preset("steel")
    with pytest.raises(cp.ParameterError, match="material: must be one of Au, Ag, Ni, Co"):
        cp.preset("gold", material="Pb")
    with pytest.raises(cp.ParameterError, match="material"):
        cp.preset("paper", material="Au")


@pytest.mark.parametrize("name", ["paper", "gold"])
def test_toml_round_trip_is_exact(tmp_path, name):
    p = cp.preset(name, radius="23.7 nm", rows=13, boundary="free", wire_resistance=True)
    path = tmp_path / "p.toml"
    cp.save_params(p, path)
    assert cp.load_params(path) == p
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left behind


def test_toml_with_units_and_preset(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text('preset = "gold"\nmaterial = "Ni"\nradius = "30 nm"\nrows = 8\n')
    p = cp.load_params(path)
    assert (p.material, p.radius, p.rows) == ("Ni", 30e-9, 8)


@pytest.mark.parametrize(
    "text, message",
    [
        ("radius = \n", r"malformed TOML: .*line 1"),
        ("rows = 3\nrows = 4\n", r"malformed TOML"),
        ("colour = 3\n", r"'colour': unknown parameter"),
        ('radius = "3 s"\n', r"radius: .*wrong dimension"),
        ("rows = [1, 2]\n", r"rows: expected a single value"),
        ("preset = 3\n", r"preset: expected text"),
    ],
)
def test_bad_toml(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(cp.CondpercError, match=message):
        cp.load_params(path)


def test_missing_toml(tmp_path):
    with pytest.raises(cp.InputFileError, match="no such parameter file"):
        cp.load_params(tmp_path / "absent.toml")


def test_describe_lists_every_field():
    text = cp.Params.describe()
    for f in dataclasses.fields(cp.Params):
        assert f.name in text
