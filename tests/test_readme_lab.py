"""The README's `condperc params` block is what the command prints today."""

import re
from pathlib import Path

from condperc.cli.main import main

README = Path(__file__).resolve().parents[1] / "README.md"
MARK = '<!-- condperc params --set etch_rate="0.5 nm/s" (derived part; tests/test_readme_lab.py) -->'


def test_readme_params_block_matches_the_command(capsys):
    text = README.read_text(encoding="utf-8")
    assert text.count(MARK) == 1
    block = re.search(re.escape(MARK) + r"\n```\n(.*?)```", text, re.S).group(1)
    assert main(["params", "--set", "etch_rate=0.5 nm/s"]) == 0
    out = capsys.readouterr().out
    derived = out.split("derived:\n", 1)[1]
    assert block == derived, "regenerate the README block from `condperc params`"
