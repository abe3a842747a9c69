"""Sphinx configuration of drake_ff's manual (MyST Markdown pages, the API
reference from the docstrings, the gallery's examples run at build time)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MPLBACKEND", "Agg")

import drake_ff  # noqa: E402

project = "drake_ff"
author = "drake_ff developers"
release = drake_ff.__version__
extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx_gallery.gen_gallery",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
master_doc = "index"
# docs/measured/*.md are fragments the pages include (docs/measure.py).
exclude_patterns = ["_build", "gallery/README.txt", "measured"]
myst_heading_anchors = 3
# The pages were the README's sections: links to the project's files (not
# pages of the manual) stay plain links.
suppress_warnings = ["myst.xref_missing", "myst.header"]
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True}
napoleon_google_docstring = True
napoleon_numpy_docstring = False
html_theme = "alabaster"
sphinx_gallery_conf = {
    "examples_dirs": "gallery",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
}
