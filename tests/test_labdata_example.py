"""examples/fit_lab_curve.py on the made-up demo model: labelled SYNTHETIC, scales recovered."""

import importlib.util
import re
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "fit_lab_curve.py"


def load_example():
    spec = importlib.util.spec_from_file_location("fit_lab_curve", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_example_with_demo_model(tmp_path, capsys, full_figures):
    example = load_example()
    assert example.main(["--demo-model", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    csv = (tmp_path / "synthetic_lab_curve.csv").read_text()
    # the data say what they are, in the file and in the figures' title
    assert csv.startswith("# SYNTHETIC data: made from the condperc model")
    assert "time (min)" in csv
    for name in ("overlay.png", "residuals.png"):
        assert (tmp_path / name).stat().st_size > 20_000
    # the table rows: name, true, fitted, std error, z; |z| < 3 for each scale
    rows = re.findall(r"^(tau \(s\)|t0 \(s\)|a)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)$", out, re.M)
    assert [r[0] for r in rows] == ["tau (s)", "t0 (s)", "a"]
    true = {r[0]: float(r[1]) for r in rows}
    assert true == {"tau (s)": example.TRUE_TIME_SCALE_S, "t0 (s)": example.TRUE_TIME_OFFSET_S,
                    "a": example.TRUE_CURRENT_SCALE}
    for _, t, est, err, z in rows:
        assert abs(float(est) - float(t)) < 3 * float(err)
        assert abs(float(z)) < 3


def test_example_with_a_result_folder(tmp_path, capsys):
    import pandas as pd

    from condperc import labdata, preset, save_params

    # a result folder with the demo model's summary and the paper preset (v0 = 50 nm)
    run = tmp_path / "run"
    run.mkdir()
    demo = labdata.demo_model()
    pd.DataFrame({"t": demo.t, "current_mean_A": demo.mean_A, "current_std_A": demo.std_A,
                  "runs": 10}).to_csv(run / "summary.csv", index=False)
    save_params(preset("paper"), run / "params.toml")
    example = load_example()
    assert example.main(["--run", str(run), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    # true etch rate v0 / tau = 50 nm / 45 s = 1.111 nm/s
    assert "(true 1.111 nm/s)" in out
    rate = float(re.search(r"implied etch rate v0 / tau = (\S+) nm/s", out).group(1))
    # the rate inherits tau's relative error (about 2 % here): 3 sigma is about 0.07 nm/s
    tau, tau_err = (float(x) for x in re.search(r"^tau \(s\)\s+\S+\s+(\S+)\s+(\S+)", out,
                                                 re.M).groups())
    assert abs(rate - 50 / 45) < 3 * (50 / 45) * tau_err / tau + 1e-3  # + print rounding
