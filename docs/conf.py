"""Sphinx configuration of the tanglenet documentation (``make docs``: warnings are errors).

Pages are Markdown (MyST); the tutorials are MyST notebooks (text), executed during the build
by myst-nb, so their outputs in the HTML are from this build and a broken example fails it.
"""

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
# the kernels draw matplotlib figures inline (an inherited MPLBACKEND=Agg would leave the pages without them)
os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"
# the tutorials' kernels import the same source tree
os.environ["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)

import tanglenet  # noqa: E402

project = "tanglenet"
author = "tanglenet developers"
copyright = "2026, tanglenet developers"
release = version = tanglenet.__version__

extensions = ["myst_nb", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax",
              "sphinx.ext.viewcode"]
exclude_patterns = ["_build", "jupyter_execute", ".jupyter_cache", "**.ipynb_checkpoints", "screenshots",
                    "reference-gallery"]  # the copied --full report (make gallery): read on its own, not a site page
source_suffix = {".md": "myst-nb", ".rst": "restructuredtext"}

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
# the theory pages link to source files outside the site (../src/...): they stay plain links
suppress_warnings = ["myst.xref_missing", "myst.header"]

nb_execution_mode = "force"          # every build runs every tutorial
nb_execution_timeout = 600
nb_execution_raise_on_error = True   # a failing cell fails the build
nb_execution_show_tb = True
nb_merge_streams = True

autodoc_member_order = "bysource"
autodoc_typehints = "none"
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_rtype = False

html_theme = "pydata_sphinx_theme"
html_title = "tanglenet"
html_theme_options = {
    "navigation_depth": 2,
    "show_toc_level": 2,
    "navbar_align": "left",
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_static_path = []
