"""``condperc validate percolation``: exact 2D percolation values recovered.

Exact values (docs/references.md): p_c = 1/2 (Sykes & Essam 1964), crossing
probability 1/2 at p_c on L x (L+1) (self-duality), ν = 4/3, β = 5/36,
γ = 43/18 (den Nijs 1979, Nienhuis 1982), so β/ν = 5/48 and γ/ν = 43/24.
The quick run (L = 16..128, 300 samples each) must find each within 3 of
its own standard errors.
"""

import json

import pytest

from condperc.cli import validate
from condperc.cli.main import main

EXACT = {
    "p_c": 1 / 2,
    "crossing_at_pc": 1 / 2,
    "nu": 4 / 3,
    "beta_over_nu": 5 / 48,
    "gamma_over_nu": 43 / 24,
    "beta": 5 / 36,
    "gamma": 43 / 18,
}


def _run_json(capsys, *extra):
    rc = main(["validate", "percolation", "--quick", "--json", "--no-progress", *extra])
    out = capsys.readouterr()
    assert rc == 0, out.err
    return json.loads(out.out)


@pytest.mark.slow
def test_quick_validation_recovers_exact_values(capsys):
    d = _run_json(capsys)
    for key in ("p_c", "p_c_err", "nu", "nu_err", "crossing_at_pc"):
        assert key in d
    for key, exact in EXACT.items():
        assert d["exact"][key] == pytest.approx(exact, rel=1e-15)
        assert abs(d[key] - exact) < 3 * d[f"{key}_err"], (key, d[key], d[f"{key}_err"])
    # The errors are small enough for the check to mean something.
    assert d["p_c_err"] < 0.005 and d["nu_err"] < 0.15 and d["crossing_at_pc_err"] < 0.02
    assert d["sizes"] == [16, 32, 64, 128] and d["samples"] == 300
    # Crossing at p = 1/2 pooled over 4 x 300 samples: binomial sigma of
    # sqrt(0.25 / 1200) = 0.0144 (the reported error is the same to 1 %).
    assert d["crossing_at_pc_err"] == pytest.approx((0.25 / 1200) ** 0.5, rel=0.01)
    # t/nu at p_c, Grassberger, Physica A 262, 251 (1999): 0.9826(8); quick mode
    # measures L = 16 and 32 with 20 samples each.
    assert abs(d["t_over_nu"] - 0.9826) < 3 * d["t_over_nu_err"]


def test_same_seed_same_result_and_text_report(capsys, monkeypatch):
    monkeypatch.setattr(validate, "conductance_exponent", lambda *a, **k: {
        "t_over_nu": 0.98, "t_over_nu_err": 0.02})
    argv = ["validate", "percolation", "--sizes", "8", "12", "16", "--samples", "60"]
    argv += ["--bootstrap", "10", "--no-progress", "--rng", "5"]
    assert main([*argv, "--json"]) == 0
    first = json.loads(capsys.readouterr().out)
    assert main([*argv, "--json"]) == 0
    second = json.loads(capsys.readouterr().out)
    first.pop("seconds"), second.pop("seconds")
    assert first == second
    assert first["correction"] is None  # fewer than 4 sizes: pure power laws
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "p_c (data collapse)" in text and "4/3 = 1.3333" in text
    assert "crossing probability at p = 1/2" in text


def test_conductance_exponent_is_reported_with_its_own_stream(capsys, monkeypatch):
    calls = []

    def conductance_exponent(sizes, samples, *, rng):
        calls.append((sizes, samples, rng))
        return {"t_over_nu": 0.98, "t_over_nu_err": 0.02}

    monkeypatch.setattr(validate, "conductance_exponent", conductance_exponent)
    argv = ["validate", "percolation", "--sizes", "8", "12", "16", "--samples", "60"]
    assert main([*argv, "--bootstrap", "10", "--no-progress", "--rng", "5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert (d["t_over_nu"], d["t_over_nu_err"]) == (0.98, 0.02)
    assert d["exact"]["t_over_nu"] == 0.9826  # Grassberger 1999
    assert d["deviation_sigma"]["t_over_nu"] == pytest.approx((0.98 - 0.9826) / 0.02)
    # Same sizes (all <= 128), the full-mode circuit sample count, own stream.
    assert calls == [([8, 12, 16], 200, [5, 1])]


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--samples", "1"], "samples: must be an integer >= 2, got 1"),
        (["--sizes", "8", "8", "8"], "sizes: need at least 3 distinct sizes"),
        (["--sizes", "1", "8", "16"], "sizes: each L must be an integer >= 2, got 1"),
        (["--bootstrap", "1"], "--bootstrap: must be at least 2, got 1"),
        (["--correction", "-1"], "--correction: must be a positive number or 'none'"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, extra, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc = main(["validate", "percolation", "--no-progress", *extra])
    out = capsys.readouterr()
    assert rc == 2 and out.out == ""
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], out.err
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_usage_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["validate", "percolation", "--samples", "many"])
    assert exc.value.code == 2
    with pytest.raises(SystemExit) as exc:
        main(["validate", "nothing"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "invalid int value: 'many'" in err and "invalid choice: 'nothing'" in err
