"""The built-in scenarios: their names and TOML text (light: no model, no controller loaded)."""

from __future__ import annotations

import tomllib
from importlib import resources

__all__ = ["builtin_description", "builtin_names", "builtin_text"]


def _folder():
    return resources.files("uwsnake.experiments") / "builtin"


def builtin_names() -> list[str]:
    """Names of the built-in scenarios.

    Returns
    -------
    list of str
        The names, sorted.

    Examples
    --------
    >>> from uwsnake.experiments import builtin_names
    >>> {"paper-case1", "paper-case2", "paper-case3", "paper-orientation"} <= set(builtin_names())
    True
    """
    return sorted(
        p.name.removesuffix(".toml") for p in _folder().iterdir() if p.name.endswith(".toml")
    )


def builtin_text(name: str) -> str:
    """The TOML text of the built-in scenario ``name`` (one of :func:`builtin_names`).

    Parameters
    ----------
    name : str
        A built-in scenario's name.

    Returns
    -------
    str
        The scenario file's text.
    """
    return (_folder() / f"{name}.toml").read_text(encoding="utf-8")


def builtin_description(name: str) -> str:
    """The ``description`` of the built-in scenario ``name`` (read, not validated).

    Parameters
    ----------
    name : str
        A built-in scenario's name.

    Returns
    -------
    str
        Its one-line description (empty if it has none).
    """
    return str(tomllib.loads(builtin_text(name)).get("description", ""))
