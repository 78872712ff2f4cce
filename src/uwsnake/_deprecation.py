"""Old call forms kept working for one release, with a DeprecationWarning (python-control's habit).

A public signature that changes keeps its earlier form for one release: the wrapper below maps
the old positional arguments (and renamed keywords) onto the new keyword-only ones and warns
once per call, naming the new form. ``inspect.signature`` (and so ``help``, Sphinx and numpydoc)
follows ``__wrapped__`` and shows the new signature only.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable, Mapping, Sequence


def legacy_positionals(
    owner: str,
    positional: Sequence[str],
    *,
    n_kept: int,
    renamed: Mapping[str, str] | None = None,
    since: str,
) -> Callable[[Callable], Callable]:
    """Accept a function's earlier positional form, warning that it is deprecated.

    Parameters
    ----------
    owner : str
        Name of the function or class shown in the warning, e.g. ``"L1AdaptiveController"``.
    positional : sequence of str
        The earlier names of the positional arguments after the ``n_kept`` kept ones, in order
        (old names; ``renamed`` maps them to the new ones).
    n_kept : int
        Number of positional arguments the new form still takes (``self`` not counted).
    renamed : mapping of str to str, optional
        Old keyword name -> new keyword name.
    since : str
        Version in which the old form was deprecated.

    Returns
    -------
    callable
        A decorator for the function (or ``__init__``).
    """
    renamed = dict(renamed or {})

    def decorate(function: Callable) -> Callable:
        @functools.wraps(function)
        def wrapper(self, *args, **kwargs):
            old = []
            if len(args) > n_kept:
                extra = args[n_kept:]
                if len(extra) > len(positional):
                    raise TypeError(
                        f"{owner}() takes at most {n_kept + len(positional)} positional "
                        f"arguments ({len(args)} given)"
                    )
                for name, value in zip(positional, extra, strict=False):
                    new = renamed.get(name, name)
                    if new in kwargs:
                        raise TypeError(f"{owner}() got multiple values for argument {new!r}")
                    kwargs[new] = value
                    old.append(name)
                args = args[:n_kept]
            for name, new in renamed.items():
                if name in kwargs:
                    if new in kwargs:
                        raise TypeError(f"{owner}() got both {name!r} and {new!r}")
                    kwargs[new] = kwargs.pop(name)
                    old.append(name)
            if old:
                keywords = ", ".join(f"{renamed.get(n, n)}=..." for n in old)
                warnings.warn(
                    f"{owner}: passing {', '.join(old)} positionally or by an old name is "
                    f"deprecated since {since} and will be removed in the next release; "
                    f"write {keywords}",
                    DeprecationWarning,
                    stacklevel=2,
                )
            return function(self, *args, **kwargs)

        return wrapper

    return decorate
