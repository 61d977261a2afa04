"""Sphinx configuration of the auv-gym documentation.

Build (from the repository root, warnings are errors, as ``make docs`` and CI run it)::

    sphinx-build -W --keep-going -b html docs docs/_build/html

The pages are Markdown (MyST). Two kinds of page are generated at build time into
``docs/_generated/`` (gitignored), so that nothing there is typed by hand:

* ``_generated/results/``: one page per folder of ``results/`` and per ``results/*.md``,
  each including the committed Markdown verbatim (``docs/_ext/results_pages.py``);
* ``_generated/api/``: the API reference, autosummary over ``auv_gym``, ``controllers``
  and ``benchmarks`` with ``:recursive:``, so a new module or sub-package appears without
  editing the docs.

The build needs no network: no intersphinx mapping is fetched.
"""

import re
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent

# Document the packages of this checkout, not an installed copy elsewhere (an editable
# install of another worktree would otherwise win).
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(DOCS / "_ext"))

# -- Project ---------------------------------------------------------------------------------

project = "auv-gym"
author = "the auv-gym contributors"
copyright = "2026, the auv-gym contributors"
# The one place the version is written is auv_gym/__init__.py (pyproject reads it there too);
# read it as text so that the version is known even if the package fails to import.
_version = re.search(
    r'^__version__ = "([^"]+)"', (ROOT / "auv_gym" / "__init__.py").read_text(), re.M
)
release = version = _version.group(1) if _version else "unknown"

# -- General ---------------------------------------------------------------------------------

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
    "results_pages",  # docs/_ext/results_pages.py
    "catalogue",  # docs/_ext/catalogue.py: the method and scenario tables
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
templates_path = ["_templates"]
# _generated/includes/: fragments that pages include (not pages of their own)
exclude_patterns = ["_build", "_generated/includes", "Thumbs.db", ".DS_Store"]

# Smart quotes and ellipses, but no dashes: "--seeds" in a docstring's prose is an option, not
# an en dash.
smartquotes_action = "qe"

myst_enable_extensions = ["colon_fence", "deflist"]
# Anchors for headings down to ###, so that pages can link to [a section](page.md#section).
myst_heading_anchors = 3

# -- API reference ---------------------------------------------------------------------------

autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {
    "members": True,
    "show-inheritance": True,
}
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
# Optional heavy dependencies (extras rl, ray; acados beside the venv): mocked so that
# `pip install -e .[docs]` is enough to build the docs.
autodoc_mock_imports = ["torch", "stable_baselines3", "ray", "acados_template"]

napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False

# Cross-references that do not resolve (e.g. a type annotation naming numpy's ndarray, which
# is not documented here, since there is no intersphinx) stay plain text rather than failing
# the build: the docstrings name many third-party types.
nitpicky = False

# -- HTML ------------------------------------------------------------------------------------

html_theme = "furo"
html_title = f"auv-gym {release}"
html_static_path: list[str] = []
