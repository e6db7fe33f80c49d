"""Sphinx configuration of the teamgames documentation (MyST Markdown, numpydoc, autodoc).

Build with ``sphinx-build -W -b html docs docs/_build/html``; ``tests/test_docs.py`` does exactly
that, with warnings as errors.  The API and CLI references are generated at build time by the local
extension ``docs/_ext/teamgames_docs.py`` (from the docstrings and from the argparse parser).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

import teamgames  # noqa: E402

project = "teamgames"
author = "the teamgames developers"
copyright = "2026, the teamgames developers"
version = release = teamgames.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "matplotlib.sphinxext.plot_directive",
    "teamgames_docs",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "conftest.py", "_ext", "**/.ipynb_checkpoints"]
templates_path: list[str] = []

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

plot_include_source = True
plot_html_show_source_link = False
plot_html_show_formats = False
plot_formats = [("png", 100)]
plot_pre_code = "import numpy as np\nimport teamgames as tg\n"

html_theme = "alabaster"
html_static_path: list[str] = []
html_title = f"teamgames {release}"

# numpydoc renames a docstring's citations per object and flags those its text does not cite;
# the module docstrings keep full reference lists on purpose.
suppress_warnings = ["ref.citation"]
