"""Sphinx configuration of condperc's documentation (``make docs``)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MPLBACKEND", "Agg")

import condperc  # noqa: E402

project = "condperc"
author = "condperc developers"
copyright = "condperc developers"  # noqa: A001
release = condperc.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "figures"]
templates_path = []

# The API reference: one page per export, generated from the docstrings.
autosummary_generate = True
autosummary_imported_members = True
autodoc_typehints = "none"  # numpydoc's Parameters sections say the types
autodoc_default_options = {"members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# MyST: the Markdown pages (the model, the design notes, the conventions)
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

# No network during the build: intersphinx only with a local inventory.
intersphinx_mapping: dict = {}

html_theme = "alabaster"
html_static_path: list = []
html_title = f"condperc {release}"
html_theme_options = {"description": "Conductive percolation in ordered nanowire arrays"}
