"""Sphinx configuration of the clampband documentation.

Build (warnings are errors, as in ``.ci/run``)::

    python3 -m sphinx -W --keep-going -b html docs docs/_build/html

The Markdown pages of ``docs/`` are read by myst-parser, the API pages are generated
from the docstrings (autosummary + numpydoc), and the scripts of ``docs/examples/`` are
run by sphinx-gallery. The layer diagram of the architecture page is drawn from the
package's import graph at every build (``_ext/layer_diagram.py``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import clampband

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE / "_ext"))

project = "clampband"
author = "clampband authors"
copyright = "2026, clampband authors"
release = version = clampband.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "layer_diagram",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
templates_path = ["_templates"]
# examples/ holds the gallery's sources (run by sphinx-gallery, not read as pages)
exclude_patterns = ["_build", "examples", "Thumbs.db", ".DS_Store"]

# Markdown: headings get anchors so that links like ``errata.md#eq-24`` resolve
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

# API pages
autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"  # the numpydoc sections give the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
# no numpydoc_validation_checks: many docstrings use the short "name : meaning" form

# Examples gallery: every plot_*.py runs at build time; an error fails the build
sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "gallery",
    "filename_pattern": r"/plot_",
    "abort_on_example_error": True,
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "show_memory": False,
    "within_subsection_order": "FileNameSortKey",
}

html_theme = "furo"
html_title = f"clampband {release}"
html_static_path: list[str] = []
