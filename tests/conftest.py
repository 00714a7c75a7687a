"""Shared test configuration."""

import os

# Figures are drawn off-screen in the tests.
os.environ.setdefault("MPLBACKEND", "Agg")
