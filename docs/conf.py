"""Sphinx configuration of the gcons_control documentation.

Build: ``python -m sphinx -W --keep-going -b html docs docs/_build/html``
(what ``.ci/run`` runs after the tests; needs ``pip install -e ".[docs]"``).
The API pages (``api/``) and the tolerance tables (``_generated/``) are
written by ``apigen.py`` at every build, from the code.
"""

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent))

os.environ.setdefault("MPLBACKEND", "Agg")

import apigen  # noqa: E402
import gcons_control  # noqa: E402

apigen.write_api(HERE / "api")
apigen.write_tolerances(HERE / "_generated")

# -- project ----------------------------------------------------------------
project = "gcons_control"
author = "the gcons_control developers"
copyright = "the gcons_control developers, BSD-3-Clause"
release = gcons_control.__version__
version = release

# -- extensions -------------------------------------------------------------
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
templates_path = ["_templates"]
exclude_patterns = ["_build", "_generated", "_ext", "_templates", "Thumbs.db", ".DS_Store",
                    "auto_examples/*.ipynb", "auto_examples/*.py", "**.codeobj.json"]

# -- autodoc / autosummary / numpydoc ---------------------------------------
autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"
# the class template lists the members with autodoc; numpydoc's own member
# tables would list them a second time
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
# numpydoc's docstring validation is off: the docstrings follow numpydoc's
# sections, but not every one of its style checks (summary line length, ...)
numpydoc_validation_checks = set()
numpydoc_xref_param_type = False

# -- markdown pages ---------------------------------------------------------
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3

# -- intersphinx: inventories are fetched only when the network allows --------
intersphinx_mapping = {}
if os.environ.get("GCONS_DOCS_INTERSPHINX"):
    intersphinx_mapping = {
        "python": ("https://docs.python.org/3", None),
        "numpy": ("https://numpy.org/doc/stable", None),
        "scipy": ("https://docs.scipy.org/doc/scipy", None),
        "networkx": ("https://networkx.org/documentation/stable", None),
        "control": ("https://python-control.readthedocs.io/en/stable", None),
        "matplotlib": ("https://matplotlib.org/stable", None),
    }

# -- the gallery: examples/*.py, run as scripts ------------------------------
sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "auto_examples",
    # every example is run (each takes seconds); none is skipped
    "filename_pattern": r".*\.py$",
    "ignore_pattern": r"__init__\.py",
    "within_subsection_order": "gallery_support.ExampleOrder",
    # the scripts save their figures into the folder given on their command
    # line and close them; the gallery gives each a folder and shows what
    # it wrote
    "reset_argv": "gallery_support.example_argv",
    "image_scrapers": ("gallery_support.written_figures",),
    "download_all_examples": False,
    "remove_config_comments": True,
    "show_memory": False,
    "abort_on_example_error": True,
}

# -- cross-references to an object by another of its public paths -------------
_ALIASES = apigen.aliases()


def _resolve_alias(app, env, node, contnode):
    """Resolve ``gcons_control.protocol.simulation.simulate`` (say) to the
    page of ``gcons_control.simulate``, where it is documented."""
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    module = node.get("py:module")
    for path in [target] + ([f"{module}.{target}"] if module else []):
        head, _, attr = path.rpartition(".")
        home = _ALIASES.get(path)
        if home is None and head in _ALIASES:      # a method or attribute
            home = f"{_ALIASES[head]}.{attr}"
        if home is not None:
            break
    else:
        return None
    py = env.get_domain("py")
    return py.resolve_xref(env, node.get("refdoc"), app.builder, node.get("reftype"),
                           home, node, contnode)


def setup(app):
    app.connect("missing-reference", _resolve_alias)


# -- HTML -------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"gcons_control {release}"
html_static_path = []
html_theme_options = {
    "navigation_with_keys": False,
    "header_links_before_dropdown": 5,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
}
html_context = {"default_mode": "light"}
