"""A real headless browser for the report tests.

The browser is Debian's Chromium (``apt-get install chromium-headless-shell``
or ``chromium``), run from the command line: ``--dump-dom`` gives the page
after its load event, and ``--enable-logging=stderr`` prints every console
message as an ``INFO:CONSOLE`` line.  Where no Chromium is installed the
browser tests are skipped with that one line.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

BROWSERS = ("chromium-headless-shell", "chromium", "chromium-browser", "google-chrome")
BROWSER = next((b for b in map(shutil.which, BROWSERS) if b), None)
needs_browser = pytest.mark.skipif(
    BROWSER is None, reason="no Chromium installed (apt-get install chromium-headless-shell)")

# Appended to a copy of the page: after the load event, count the images and
# those the browser decoded.
PROBE = ("<script>window.addEventListener('load', () => { const i = Array.from(document.images);"
         " document.body.setAttribute('data-probe', i.length + ' ' +"
         " i.filter(x => x.complete && x.naturalWidth > 0).length); });</script>")


def open_in_browser(page: Path) -> tuple[int, int, list[str]]:
    """(images, images loaded, console messages) of ``page`` in headless Chromium."""
    def chromium(path):
        return subprocess.run(
            [BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr",
             "--v=0", "--virtual-time-budget=5000", "--dump-dom", path.resolve().as_uri()],
            capture_output=True, text=True, timeout=120, check=True)

    console = re.findall(r"INFO:CONSOLE[^\n]*", chromium(page).stderr)
    probe = page.with_name(f".probe-{page.name}")
    probe.write_text(page.read_text(encoding="utf-8").replace("</body>", PROBE + "</body>"),
                     encoding="utf-8")
    try:
        dom = chromium(probe).stdout
    finally:
        probe.unlink()
    found = re.search(r'data-probe="(\d+) (\d+)"', dom)
    assert found, "the probe did not run"
    return int(found[1]), int(found[2]), console
