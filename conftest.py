"""Doctest collection of ``src/uwsnake`` (``--doctest-modules``, pyproject's pytest section).

A module that needs an optional extra is left out of the doctests when the extra is not
installed (``make test`` installs them all through the ``test`` extra), so a runtime-only
installation still runs every other module's Examples.
"""

import importlib.util

#: Source folders whose modules import an optional package at import time.
OPTIONAL = {"src/uwsnake/envs/*.py": "gymnasium"}

collect_ignore_glob = [
    pattern for pattern, package in OPTIONAL.items() if importlib.util.find_spec(package) is None
]
