"""Sphinx configuration of the drake_robctl documentation (``scripts/docs`` builds it)."""

from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
# The package of this checkout (not whatever the environment has installed), and the
# extensions beside this file.
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(DOCS / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

import drake_robctl

# numpydoc reports a docstring section it does not know as a Python warning, which -W does not
# see: in this package's docstrings it is an error (the section would be dropped); in Drake's
# own docstrings (of inherited members, "Inputs", "Building Large Diagrams", ...) it is not
# ours to fix, so it is silenced.
warnings.filterwarnings("error", message=r"Unknown section .* in /.*", category=UserWarning,
                        module="numpydoc")
warnings.filterwarnings("ignore", message=r"Unknown section .* in the docstring of \w+$",
                        category=UserWarning, module="numpydoc")

project = "drake_robctl"
author = "drake_robctl authors"
copyright = "drake_robctl authors"
release = version = drake_robctl.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_nb",
    "pydrake_system",
    "robctl_pages",
    "template_systems",
    "robctl_xref",
]

html_static_path = ["_static"]
exclude_patterns = ["_build", "**.ipynb_checkpoints"]
root_doc = "index"
html_theme = "furo"
html_title = f"drake_robctl {release}"

# ---- API reference: autodoc over every public module, each object documented once --------
autodoc_default_options = {
    "members": True,
    "undoc-members": False,
    "ignore-module-all": True,  # document an object where it is defined, not where re-exported
    "member-order": "bysource",
}
autodoc_typehints = "none"  # numpydoc's Parameters sections say the types
autodoc_mock_imports: list[str] = []
numpydoc_show_class_members = False
# an Attributes section as attribute entries, so that :attr: references reach them
numpydoc_attributes_as_param_list = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()

# ---- notebooks: rendered with the outputs they were committed with, never executed here ------
nb_execution_mode = "off"
nb_merge_streams = True
myst_enable_extensions = ["dollarmath", "amsmath"]
suppress_warnings = [
    # The notebooks' own heading levels (a chapter notebook may start at "##").
    "myst.header",
]
