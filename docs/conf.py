"""Sphinx configuration of uwsnake's documentation site (``make docs``).

The site: the Markdown pages of docs/ (MyST), the API reference generated from the docstrings
(``_ext/api_pages.py`` writes one page per public module into ``api/`` at build time), the
tutorial and the gallery of ``examples/`` (sphinx-gallery runs the scripts and renders their
figures at build time). ``make docs`` builds it with ``-W --keep-going -n``: every warning is
an error and every cross-reference must resolve.

Intersphinx without a network: the links into numpy, scipy, python-control, Gymnasium,
matplotlib, pandas and Python's documentation need those projects' ``objects.inv``. No installed
package ships one, so each project is looked up, in order, in ``docs/_inventories/NAME.inv`` (a
local copy: ``make docs-inventories`` fetches them where the network allows), in
``UWSNAKE_INVENTORIES`` (a directory of NAME.inv files) and, only with ``UWSNAKE_DOCS_ONLINE=1``
and when the project's site answers, online (the build makes no connection unless asked). A
project with no inventory reachable is left out of ``intersphinx_mapping`` (the build says so),
and references to its names are ignored by nitpicky mode (``nitpick_ignore_regex`` below)
instead of failing: they render as plain code, not links. Everything inside uwsnake must resolve
in every case.
"""

from __future__ import annotations

import os
import pathlib
import socket
import sys
import urllib.parse

DOCS = pathlib.Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(DOCS / "_ext"))
sys.path.insert(0, str(ROOT / "src"))

import api_pages  # noqa: E402  (docs/_ext, on the path above)
from inventories import INTERSPHINX  # noqa: E402  (docs/_ext)

import uwsnake  # noqa: E402

project = "uwsnake"
author = "uwsnake developers"
copyright = "uwsnake developers, BSD 3-Clause"  # noqa: A001 - Sphinx's name
release = uwsnake.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "api_pages",  # docs/_ext: re-exported and unqualified uwsnake names resolve
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_inventories", "_ext", "tutorial_src", "**.ipynb_checkpoints"]
templates_path = []

# --- the Markdown pages (MyST) --------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3  # [text](page.md#a-heading) links resolve
suppress_warnings = [
    "myst.header",  # pages written for GitHub may skip a heading level
    # a module docstring's numpydoc References are cited from its classes' docstrings, which
    # numpydoc renders as separate blocks: the citations are used, docutils cannot tell
    "ref.citation",
    # sphinx_gallery_conf holds the figure scraper (a function): rebuilt in full when it changes
    "config.cache",
]

# --- the API reference ----------------------------------------------------------------------
api_pages.write(DOCS / "api")
autosummary_generate = False  # the pages are written above, one per module
autodoc_typehints = "none"  # types are in the numpydoc sections, as numpy's reference does
autodoc_member_order = "bysource"
autodoc_default_options = {"inherited-members": False}
numpydoc_show_class_members = False  # autodoc's :members: documents them
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_attributes_as_param_list = False  # each attribute a target (:attr: links resolve)
numpydoc_validation_checks: set[str] = set()  # validated by tests/test_numpydoc.py instead
default_role = "code"  # `x` in a docstring is code, as on GitHub

# --- intersphinx: local inventories first, then online, else ignored -----------------------
#: Modules of the standard library and of packages without a mapping, whose names docstrings
#: cite (argparse, threadpoolctl, dask, mcap, ...): always ignored by nitpicky mode, each for
#: the reason given.
ALWAYS_IGNORED = {
    "threadpoolctl": "no Sphinx inventory published",
    "dask": "optional extra (distributed); not linked",
    "distributed": "optional extra (distributed); not linked",
    "mcap": "optional extra (mcap); no Sphinx inventory published",
    "rosbags": "optional extra (ros); not linked",
    "numba": "a compiler detail, not linked",
    "tqdm": "no Sphinx inventory published",
    "imageio_ffmpeg": "no Sphinx inventory published",
    "stable_baselines3": "optional extra (rl); not linked",
}


def _inventory(name: str, url: str):
    """The inventory location for ``name``: a local file, the online site, or None."""
    for folder in (DOCS / "_inventories", os.environ.get("UWSNAKE_INVENTORIES")):
        if folder and (pathlib.Path(folder) / f"{name}.inv").is_file():
            return str(pathlib.Path(folder) / f"{name}.inv")
    if os.environ.get("UWSNAKE_DOCS_ONLINE") != "1":  # no connection unless asked for
        return None
    host = urllib.parse.urlsplit(url).hostname
    try:
        socket.create_connection((host, 443), timeout=3).close()
    except OSError:
        return None
    return "online"


intersphinx_mapping = {}
nitpick_ignore_regex = [(r"py:.*", rf"(?s){module}(\..*)?") for module in ALWAYS_IGNORED]
# private names (a leading underscore somewhere) are not documented: base classes shown by
# show-inheritance and docstrings that point into the implementation render as plain code
nitpick_ignore_regex += [(r"py:.*", r"(.*\.)?_[A-Za-z].*")]
unlinked = []
for _name, (_url, _modules) in INTERSPHINX.items():
    _where = _inventory(_name, _url)
    if _where is None:
        unlinked.append(_name)
        nitpick_ignore_regex += [(r"py:.*", rf"(?s){module}(\..*)?") for module in _modules]
    else:
        intersphinx_mapping[_name] = (_url, None if _where == "online" else _where)
if "python" in unlinked:  # built-in names (float, ValueError, ...) come from Python's inventory
    import builtins

    nitpick_ignore_regex += [(r"py:.*", rf"{name}") for name in dir(builtins)]
    nitpick_ignore_regex += [
        (r"py:.*", rf"(?s){module}(\..*)?") for module in sorted(sys.stdlib_module_names)
    ]
if unlinked:
    print(f"intersphinx: no inventory reachable for {', '.join(unlinked)}; their names unlinked")
intersphinx_timeout = 10

# --- tutorial and gallery (sphinx-gallery) --------------------------------------------------
import figure_scraper  # noqa: E402  (docs/_ext)


def _scratch_copy(source: pathlib.Path, name: str) -> str:
    """Copy a folder of scripts under _build/ (they run there and write their files there)."""
    target = DOCS / "_build" / "scripts" / name
    target.mkdir(parents=True, exist_ok=True)
    for path in sorted(source.iterdir()):
        if path.suffix in (".py", ".rst") and path.is_file():
            copy = target / path.name
            if not copy.exists() or copy.read_bytes() != path.read_bytes():
                copy.write_bytes(path.read_bytes())
    return str(target)


sphinx_gallery_conf = {
    "examples_dirs": [
        _scratch_copy(ROOT / "examples", "examples"),
        _scratch_copy(DOCS / "tutorial_src", "tutorial"),
    ],
    "gallery_dirs": ["gallery", "tutorial"],
    "filename_pattern": r"/(?!train_ppo)[^/]+\.py$",  # every script runs except PPO training
    "ignore_pattern": r"__init__\.py",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib", figure_scraper.uwsnake_figures),
    "reset_modules": ("matplotlib",),
    "show_memory": False,
    "plot_gallery": "True",
}

# --- HTML -----------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"uwsnake {release}"
html_static_path = ["_static"]
html_logo = None
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 6,
    "navbar_align": "left",
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_show_sourcelink = False
nitpicky = True
