"""The intersphinx projects of the site, and a download of their inventories for offline use.

``python docs/_ext/inventories.py docs/_inventories`` (``make docs-inventories``) saves each
project's ``objects.inv`` as ``NAME.inv``; ``docs/conf.py`` reads those files first, so a
machine without network access then builds the site with its links into numpy, scipy,
python-control, Gymnasium, matplotlib and Python. The files are not committed.
"""

from __future__ import annotations

import pathlib
import sys
import urllib.request

#: name -> (documentation root, modules whose names the docstrings cite).
INTERSPHINX = {
    "python": ("https://docs.python.org/3", ("python", "sys", "os", "pathlib", "collections")),
    "numpy": ("https://numpy.org/doc/stable", ("numpy", "np")),
    "scipy": ("https://docs.scipy.org/doc/scipy", ("scipy",)),
    "control": ("https://python-control.readthedocs.io/en/latest", ("control",)),
    "gymnasium": ("https://gymnasium.farama.org", ("gymnasium",)),
    "matplotlib": ("https://matplotlib.org/stable", ("matplotlib", "mpl_toolkits")),
    "pandas": ("https://pandas.pydata.org/docs", ("pandas",)),
}


def download(out_dir: pathlib.Path, *, timeout: float = 30.0) -> list[str]:
    """Save every project's ``objects.inv`` as ``out_dir/NAME.inv``; return the failures."""
    out_dir.mkdir(parents=True, exist_ok=True)
    failed = []
    for name, (url, _) in INTERSPHINX.items():
        try:
            with urllib.request.urlopen(f"{url}/objects.inv", timeout=timeout) as answer:
                data = answer.read()
        except OSError as error:
            failed.append(f"{name}: {error}")
            continue
        temporary = out_dir / f".{name}.inv.tmp"
        temporary.write_bytes(data)
        temporary.replace(out_dir / f"{name}.inv")
    return failed


if __name__ == "__main__":
    problems = download(pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "docs/_inventories"))
    for line in problems:
        print(f"not saved: {line}", file=sys.stderr)
    sys.exit(1 if problems else 0)
