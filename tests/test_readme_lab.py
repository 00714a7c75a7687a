"""The README's `condperc params` block and its summary.csv table are what the code writes."""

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


def test_readme_column_table_names_every_summary_column():
    # the table under "What `make run` finds": its second column names the columns
    import condperc as cp

    text = README.read_text(encoding="utf-8")
    table = text.split("| symbol | `summary.csv` column | meaning |\n", 1)[1].split("\n\n")[0]
    named = set()
    for row in table.splitlines()[1:]:
        cells = row.split("|")
        named |= set(re.findall(r"`([a-z_A-Z]+)`", cells[2]))
        named |= {"time_s", "exposed_length_nm"} & set(re.findall(r"`([a-z_A-Z]+)`", cells[3]))
    params = cp.preset("paper", rows=3, cols=3, t_max=2.0, etch_rate="0.5 nm/s")
    result = cp.run_experiment(params, runs=1, rng=1, progress=False)
    assert named == set(result.summary.columns)
