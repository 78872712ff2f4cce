"""Regenerate the key table of ``docs/scenarios.md``: ``python -m uwsnake.experiments.docs``."""

from __future__ import annotations

import pathlib
import re
import sys

from uwsnake.experiments.schema import schema_markdown
from uwsnake.io import atomic_write

__all__ = ["main"]


def main(path: str = "docs/scenarios.md") -> None:
    """Rewrite the block between the key markers of ``path``.

    Parameters
    ----------
    path : str, optional
        The Markdown page holding ``<!-- BEGIN KEYS -->`` and ``<!-- END KEYS -->``
        (default ``docs/scenarios.md``, relative to the working directory).
    """
    target = pathlib.Path(path)
    text = target.read_text(encoding="utf-8")
    new = re.sub(
        r"(<!-- BEGIN KEYS -->\n).*(<!-- END KEYS -->)",
        lambda m: m.group(1) + schema_markdown() + m.group(2),
        text,
        flags=re.S,
    )
    with atomic_write(target) as handle:
        handle.write(new)


if __name__ == "__main__":
    main(*sys.argv[1:])
