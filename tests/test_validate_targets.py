"""``condperc validate mechanics`` and ``condperc validate circuits``."""

import json

import pytest

from condperc.cli.main import main


@pytest.mark.parametrize("target, n_checks", [
    ("mechanics", 13),
    pytest.param("circuits", 3, marks=pytest.mark.ngspice),
])
@pytest.mark.slow
def test_every_check_passes(capsys, target, n_checks):
    assert main(["validate", target, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["all_ok"] and len(data["checks"]) == n_checks
    for check in data["checks"]:
        assert abs(check["deviation"]) <= check["tolerance"], check


def test_text_report(capsys):
    assert main(["validate", "circuits"]) == 0
    out = capsys.readouterr().out
    assert "155/74" in out and "g rows / (cols - 1)" in out
