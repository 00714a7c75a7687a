"""A sweep point is what ``condperc run`` builds from the same preset and settings."""

from __future__ import annotations

import pytest

from condperc import physics
from condperc._params import MATERIALS, PAPER_V0, load_params, preset
from condperc.cli.main import main

SMALL = ["--set", "rows=4", "--set", "cols=4", "--set", "t_max=2", "--runs", "1", "--quiet"]


def _params(folder):
    return load_params(folder / "params.toml").to_dict()  # a complete set: read as written


def test_every_sweep_point_has_the_params_run_writes(tmp_path):
    out = tmp_path / "sweep"
    assert main(["sweep", "--preset", "gold", "--set", "material=Au,Ni",
                 "--set", "radius=20 nm,25 nm", *SMALL, "--out", str(out)]) == 0
    folders = sorted(p for p in out.iterdir() if p.is_dir())
    assert len(folders) == 4
    for folder, (material, radius) in zip(folders, [("Au", "20 nm"), ("Au", "25 nm"),
                                                    ("Ni", "20 nm"), ("Ni", "25 nm")],
                                          strict=True):
        ran = tmp_path / f"run-{material}-{radius[:2]}"
        assert main(["run", "--preset", "gold", "--set", f"material={material}",
                     "--set", f"radius={radius}", *SMALL, "--no-figures",
                     "--out", str(ran)]) == 0
        swept, single = _params(folder), _params(ran)
        assert swept == single
        # the numbers come from the material table and the v0 matching, not from Au
        m = MATERIALS[material]
        assert swept["youngs_modulus"] == m.youngs_modulus and swept["hamaker"] == m.hamaker
        r = float(radius[:2]) * 1e-9
        ref = physics.pair_snap_in_length(20e-9, 10e-9, 7.8e7, 1e-20)  # the paper preset
        new = physics.pair_snap_in_length(r, 10e-9, m.youngs_modulus, m.hamaker)
        assert swept["v0"] == pytest.approx(PAPER_V0 * new / ref, rel=1e-12)


def test_before_the_fix_ni_ran_with_au_constants():
    # the issue: the point labelled Ni had E = 78 GPa (Au); now 200 GPa
    from condperc.experiment import sweep_points

    points = sweep_points("gold", {"material": ["Au", "Ni"]})
    assert [p.youngs_modulus for _, p in points] == [78e9, 200e9]
    assert points[1][1] == preset("gold", material="Ni")


def test_material_on_a_parameter_file_is_refused(tmp_path, capsys):
    config = tmp_path / "p.toml"
    config.write_text('preset = "gold"\nrows = 4\n')
    out = tmp_path / "sweep"
    assert main(["sweep", "--config", str(config), "--set", "material=Au,Ni", "--quiet",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "material: changing it on a parameter file" in err and len(err.splitlines()) == 1
    assert not out.exists()
