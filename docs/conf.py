"""Sphinx configuration of the tsfuzzy-testbed documentation.

Build (warnings are errors, as in CI: ``tests/docs/test_docs.py``)::

    python -m sphinx -W -b html docs docs/_build/html

The theorem reference (``_generated/theorems.md``) is generated from the theorem records of
``tsfuzzy.controllers.lmi.registry`` on every build, so it cannot drift from the code.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))          # the generator below
os.environ.setdefault("MUJOCO_GL", "osmesa")

project = "tsfuzzy-testbed"
author = "the tsfuzzy-testbed developers"
release = version = "0.1.0"

extensions = ["myst_parser", "sphinx.ext.autodoc", "numpydoc", "sphinx.ext.mathjax"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
master_doc = "index"
exclude_patterns = ["_build"]
myst_enable_extensions = ["colon_fence"]
myst_heading_anchors = 3
autodoc_default_options = {"members": False}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_validation_checks: set = set()
numpydoc_xref_param_type = False
html_theme = "alabaster"
html_static_path: list = []
nitpicky = False
suppress_warnings = ["myst.header"]


def _generate(app) -> None:
    from gen_theorems import write_theorem_reference

    write_theorem_reference(HERE / "_generated" / "theorems.md")


def setup(app):
    app.connect("builder-inited", _generate)
