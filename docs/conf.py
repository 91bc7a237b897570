"""Sphinx configuration of the simlie site (``make docs``).

Built offline: math is rendered by MathJax served from the site itself
(``_ext/mathjax_local.py``), the derivation, errata and accuracy pages are generated
during the build (``_ext/simlie_docs.py``), and there is no intersphinx.
"""

from __future__ import annotations

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path[:0] = [str(DOCS.parent), str(DOCS / "_ext")]

import simlie  # noqa: E402

project = "simlie"
author = "the simlie developers"
copyright = "the simlie developers"
release = version = simlie.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "mathjax_local",
    "simlie_docs",
    "simlie_pages",
    "matplotlib.sphinxext.plot_directive",
]

exclude_patterns = ["_build", "README.md", "accuracy.py"]
nitpicky = True
# Numpydoc fields are rendered as text: their types ("array_like, shape (..., 7)") are
# descriptions, not cross-reference targets.
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_param = False
napoleon_use_rtype = False
napoleon_use_ivar = True
# Attributes like Parameters: plain text types. Module docstrings may have a Conventions
# section (simlie.sim3).
napoleon_custom_sections = [("Attributes", "params_style"), "Conventions"]
# Signatures without annotations: the docstrings say the shapes, which the type aliases
# (FloatArray, Any) do not.
autodoc_typehints = "none"
autodoc_member_order = "groupwise"
autodoc_default_options = {"members": True, "undoc-members": True}

# Figures (docs/figures.rst, docs/interpolation.rst) are drawn during the build by the
# paper_figures/ scripts through matplotlib's plot directive: PNG only, no source links.
plot_formats = [("png", 110)]
plot_html_show_source_link = False
plot_html_show_formats = False
plot_include_source = False
plot_apply_rcparams = True
plot_rcparams = {"figure.dpi": 110, "savefig.dpi": 110, "font.size": 10}

html_theme = "furo"
html_title = f"simlie {release}"
# simlie.css: furo's table wrapper fitted to the column (its padding inside its width).
html_static_path = ["_static"]
html_css_files = ["simlie.css"]
html_show_sourcelink = False
