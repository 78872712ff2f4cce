"""Package facades that load their names on first use (PEP 562).

A facade lists ``name -> defining module``; importing the package then costs nothing, and a
name loads its module (and that module's dependencies: numba, python-control, matplotlib)
only when it is used. ``from package import Name`` works as with eager imports.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable

from uwsnake._deprecation import UwsnakeDeprecationWarning


def lazy_exports(package: str, exports: dict[str, str]) -> tuple[Callable, Callable, list]:
    """Return ``(__getattr__, __dir__, __all__)`` for the facade of ``package``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : dict of str to str
        Each public name and the module that defines it.
    """
    namespace = importlib.import_module(package).__dict__

    def __getattr__(name: str):
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(exports[name]), name)
        namespace[name] = value  # later look-ups are plain attribute access
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *exports})

    return __getattr__, __dir__, sorted(exports)


def moved_exports(old: str, names: dict[str, str]) -> tuple[Callable, Callable]:
    """Return ``(__getattr__, __dir__)`` for a module whose names moved elsewhere.

    Each name still loads from ``old`` for one release, with a :class:`DeprecationWarning`
    that names its new module.

    Parameters
    ----------
    old : str
        The former module's ``__name__``.
    names : dict of str to str
        Each moved name and the module that now defines it.
    """
    namespace = importlib.import_module(old).__dict__

    def __getattr__(name: str):
        if name not in names:
            raise AttributeError(f"module {old!r} has no attribute {name!r}")
        warnings.warn(
            f"{old}.{name} moved to {names[name]}.{name}; import it from there "
            "(the old path goes in the next release)",
            UwsnakeDeprecationWarning,
            stacklevel=2,
        )
        return getattr(importlib.import_module(names[name]), name)

    def __dir__() -> list[str]:
        return sorted({*namespace, *names})

    return __getattr__, __dir__
