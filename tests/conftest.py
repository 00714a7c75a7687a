"""Shared test configuration."""

import os

# Figures are drawn off-screen in the tests.
os.environ.setdefault("MPLBACKEND", "Agg")


def pytest_collection_modifyitems(config, items):
    """Skip the ``ngspice`` tests where ngspice is not installed, except in CI.

    (A cheap check: the ngspice binary, which Debian installs with the library.)
    CI (``CI=true``, as root) installs Debian's ngspice and libngspice0-dev
    through ``make test``, so there a missing ngspice is a failure, not a skip.
    """
    import pytest

    from condperc.circuit import ngspice_available

    if os.environ.get("CI", "").lower() == "true" or ngspice_available("batch"):
        return
    skip = pytest.mark.skip(reason="ngspice is not installed (apt-get install ngspice "
                                   "libngspice0-dev)")
    for item in items:
        if "ngspice" in item.keywords:
            item.add_marker(skip)
