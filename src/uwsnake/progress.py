"""Progress bars for long work, on a terminal only (quiet when stderr is not a terminal)."""

from __future__ import annotations

import sys

__all__ = ["progress_bar", "wants_progress"]


def wants_progress(progress: bool | None, amount: int, *, threshold: int) -> bool:
    """``progress`` if given, else whether stderr is a terminal and ``amount >= threshold``.

    Parameters
    ----------
    progress : bool or None
        The caller's choice (``None``: decide here).
    amount : int
        The amount of work.
    threshold : int
        Keyword-only. The least amount that shows a bar by default.

    Returns
    -------
    bool
        Whether to show a progress bar.
    """
    if progress is not None:
        return bool(progress)
    return amount >= threshold and sys.stderr.isatty()


def progress_bar(total: int, *, unit: str, show: bool, description: str | None = None):
    """A tqdm bar over ``total`` ``unit``s, or a silent stand-in when ``show`` is False.

    Parameters
    ----------
    total : int
        The amount of work.
    unit : str
        Keyword-only. Its unit, shown by the bar.
    show : bool
        Keyword-only. Whether to show a bar.
    description : str, optional
        Keyword-only. The bar's label.

    Returns
    -------
    tqdm.tqdm
        The bar (disabled when ``show`` is False); call ``update(n)`` and ``close()``.
    """
    from tqdm import tqdm  # loaded on first use

    return tqdm(total=total, unit=unit, disable=not show, leave=False, desc=description)
