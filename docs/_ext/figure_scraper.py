"""sphinx-gallery scraper for uwsnake's figures, which are not pyplot figures.

uwsnake's plotting functions return :class:`matplotlib.figure.Figure` objects made without
pyplot (thread-safe, nothing left open), so sphinx-gallery's matplotlib scraper, which asks
pyplot for its open figures, does not see them. This scraper looks in the script's namespace
after each code block for figures it has not shown yet, and for image files (GIF, PNG) whose
paths the script holds, and renders both on the page.
"""

from __future__ import annotations

import os
import pathlib
import shutil

from matplotlib.figure import Figure
from sphinx_gallery.scrapers import figure_rst

IMAGE_SUFFIXES = (".gif", ".png")


def uwsnake_figures(block, block_vars, gallery_conf):
    """Save the new figures and image files of one code block; return their reST."""
    namespace = block_vars["example_globals"]
    shown = namespace.setdefault("__uwsnake_shown__", set())
    paths = []
    iterator = block_vars["image_path_iterator"]
    for value in list(namespace.values()):
        for item in value if isinstance(value, list | tuple) else (value,):
            if id(item) in shown:
                continue
            if isinstance(item, Figure):
                shown.add(id(item))
                target = next(iterator)
                item.savefig(target, dpi=item.dpi)
                paths.append(target)
            elif isinstance(item, pathlib.Path) and item.suffix in IMAGE_SUFFIXES:
                if item.is_file():
                    shown.add(id(item))
                    target = os.path.splitext(next(iterator))[0] + item.suffix
                    shutil.copyfile(item, target)
                    paths.append(target)
    return figure_rst(paths, gallery_conf["src_dir"])
