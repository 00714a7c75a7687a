"""``condperc report DIR``: one self-contained page, opened in a real headless browser."""

from __future__ import annotations

import shutil

import pytest
from _browser import needs_browser, open_in_browser

import condperc as cp
from condperc.cli.main import main

# with tests/test_experiment.py and test_plotting.py, on one xdist worker (pytest
# --dist loadgroup): the report is of their experiment (tests/conftest.py)
pytestmark = pytest.mark.xdist_group("experiment")


@pytest.fixture(scope="module")
def folder(free_experiment, tmp_path_factory):
    """A copy of the session's experiment folder (seed 3, t = 1..16) without its figures.

    The array conducts, so the report draws all five figures and the movie.
    """
    out = tmp_path_factory.mktemp("report") / "run"
    shutil.copytree(free_experiment[1], out)
    shutil.rmtree(out / "figures")
    return out


def test_report_command_writes_one_self_contained_page(folder, capsys):
    assert main(["report", str(folder)]) == 0
    page = folder / "report.html"
    assert capsys.readouterr().out.strip() == f"report: {page}"
    text = page.read_text(encoding="utf-8")
    # figures inline, nothing fetched from the folder
    assert "src='figures/" not in text
    assert text.count("src='data:image/png;base64,") == 5
    assert text.count("src='data:image/gif;base64,") == 1
    assert f"<td>condperc version</td><td>{cp.__version__}</td>" in text
    assert "<td>seed</td><td>3</td>" in text
    assert "<td>bias_voltage</td><td>100 mV</td>" in text
    # the summary table has one row per etch time (16) besides its header
    summary = text.split("<h2>Summary</h2>", 1)[1].split("</table>", 1)[0]
    assert summary.count("<tr>") == 17


def test_report_of_a_folder_that_is_not_a_result(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    assert "not a finished condperc result folder" in capsys.readouterr().err


@needs_browser
def test_the_browser_check_sees_broken_images_and_console_errors(tmp_path):
    # the check itself can fail: a missing image and a console error are caught
    page = tmp_path / "bad.html"
    page.write_text("<!DOCTYPE html><html><body><img src='missing.png'>"
                    "<script>console.error('boom')</script></body></html>")
    images, loaded, console = open_in_browser(page)
    assert (images, loaded) == (1, 0)
    assert len(console) == 1 and '"boom"' in console[0]


@needs_browser
def test_report_loads_in_a_browser_with_every_image(folder, tmp_path):
    main(["report", str(folder), "--out", str(tmp_path / "moved.html")])
    # moved away from its folder: the page must still show every figure
    images, loaded, console = open_in_browser(tmp_path / "moved.html")
    assert images == 6 and loaded == images
    assert console == []
