"""Sphinx configuration of the static HTML book (``make book``).

The book is built from a staging folder (``build/book-src``, written by ``make book``) that
keeps the repository's layout -- ``notebooks/*.ipynb`` and ``docs/*.md`` -- so every link
in a notebook (``../docs/MODEL.md``) and in the guides (``../notebooks/...``) resolves as it
does on disk. Notebooks are rendered as executed and stored, never run again
(``nb_execution_mode = "off"``); MathJax is served from the book itself, so the pages need
no network.
"""

import json
from pathlib import Path

project = "The nonlinear vehicle-bridge workbook"
author = "vbi-workbook contributors"
copyright = "the vbi-workbook contributors (BSD-3-Clause)"

extensions = [
    "myst_nb",  # notebooks and MyST Markdown
    "sphinx-mathjax-offline",  # MathJax in _static/, not from a CDN
]
root_doc = "notebooks/00_start_here"  # the front page
nb_execution_mode = "off"  # render the stored outputs; do not execute
# a page without a kernel: each app's stored initial figure (image/png), not a widget view
# whose JavaScript would come from a CDN
nb_mime_priority_overrides = [
    ("html", "application/vnd.jupyter.widget-view+json", None),
    ("html", "application/vnd.jupyter.widget-state+json", None),
]
nb_ipywidgets_js = {}  # no require.js / widget manager from a CDN: the pages are static
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3
exclude_patterns = ["_build", "**.ipynb_checkpoints"]
suppress_warnings = ["myst.header"]  # notebooks may skip heading levels (## after #)

html_theme = "sphinx_book_theme"
html_title = "Nonlinear vehicle-bridge workbook"
html_theme_options = {"show_toc_level": 2}
html_context = {"default_mode": "light"}  # (an unset mode logs a console error)
html_static_path = []
html_extra_path = ["_extra"]  # index.html: a redirect to the front page

#: pages in reading order: the front page's hidden table of contents
PAGES = ["notebooks/01_derivation", "notebooks/02_validation_moving_mass",
         "notebooks/03_validation_moving_oscillator", "notebooks/04_time_histories",
         "notebooks/05_roughness", "notebooks/06_impact_span_damping",
         "notebooks/07_impact_prestress", "notebooks/08_impact_speed",
         "notebooks/09_critical_reproduction", "notebooks/10_fe_crosscheck",
         "notebooks/11_monte_carlo",
         "notebooks/12_vehicle_library",
         "docs/MODEL", "docs/references", "docs/instructor", "docs/troubleshooting",
         # the students' book: the edition's own docs/, beside its notebooks
         "notebooks/docs/MODEL", "notebooks/docs/references", "notebooks/docs/troubleshooting"]


def _front_page_toc(app, docname, source):
    """Give the front page (a notebook, unchanged on disk) a hidden table of contents, so
    the book's sidebar lists every page."""
    if docname != root_doc:
        return
    nb = json.loads(source[0])
    here = Path(app.srcdir)  # the students' book has no instructor's guide
    entries = "\n".join(f"/{page}" for page in PAGES
                         if any((here / f"{page}{ext}").exists() for ext in (".md", ".ipynb")))
    nb["cells"].append({"cell_type": "markdown", "id": "book-toc", "metadata": {}, "source":
                        f"```{{toctree}}\n:hidden:\n:maxdepth: 1\n\n{entries}\n```\n"})
    source[0] = json.dumps(nb)


def setup(app):
    app.connect("source-read", _front_page_toc)
