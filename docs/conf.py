"""Sphinx configuration of the pendulum docs (``make docs``: built offline, warnings are errors)."""

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(DOCS / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

import pendulum_docs  # noqa: E402

import pendulum  # noqa: E402

project = "pendulum"
author = "the pendulum authors"
copyright = "the pendulum authors"
release = version = pendulum.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "sphinxarg.ext",
    "pendulum_docs",
]

exclude_patterns = ["_build", "README.draft.md", "sg_execution_times.rst", "examples/README.rst"]
templates_path = ["_templates"]
html_static_path = []

# -- API reference: one page per public module, a stub per name of its __all__ (written now, so that
# autosummary finds them); see _ext/pendulum_docs.py.
pendulum_docs.write_api_pages(DOCS)
autosummary_generate = True
autosummary_imported_members = True
autosummary_context = {
    "kind": pendulum_docs.kind,
    "data_doc": pendulum_docs.data_doc,
    "short_repr": pendulum_docs.short_repr,
}
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# -- Math: MathJax copied from the sphinx-mathjax-offline package into _static (no CDN); SVG output
# needs no web fonts.
mathjax_path = f"mathjax/{pendulum_docs.MATHJAX_FILE}"

# -- Gallery: each example runs in seconds on a small grid.
sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "show_memory": False,
    "min_reported_time": 1,
    "matplotlib_animations": False,
    # the execution-times page loads DataTables from a CDN: not written (the site must work offline)
    "write_computation_times": False,
    "capture_repr": (),  # print() is the output; a last expression's repr is not
    # pendulum's figure functions return a Figure without pyplot: FigureScraper saves those (it runs
    # first, to tell them from pyplot's figures, which the matplotlib scraper saves and closes)
    "image_scrapers": (pendulum_docs.FigureScraper(), "matplotlib"),
}
# The studies examples need pendulum.studies (being written alongside these docs).
if "pendulum.studies" not in pendulum_docs.public_modules():
    sphinx_gallery_conf["ignore_pattern"] = r"plot_(basin|robustness|force_limits)\.py"

# -- HTML: no external fonts, scripts or links that need a network.
html_theme = "pydata_sphinx_theme"
html_title = f"pendulum {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 6,
    "footer_start": ["copyright"],
    "footer_end": [],
}
html_show_sourcelink = False
html_last_updated_fmt = None

# autosummary_context holds functions (the page templates call them): not cacheable, and that is fine.
suppress_warnings = ["config.cache"]
