"""Old call forms kept working for one release, with a DeprecationWarning (python-control's habit).

A public signature that changes keeps its earlier form for one release: the wrapper below maps
the old positional arguments (and renamed keywords) onto the new keyword-only ones and warns
once per call, naming the new form. ``inspect.signature`` (and so ``help``, Sphinx and numpydoc)
follows ``__wrapped__`` and shows the new signature only.
"""

from __future__ import annotations

import functools
import inspect
import warnings
from collections.abc import Callable, Mapping

#: The release that deprecates the forms kept by :func:`legacy_positionals` so far.
SINCE = "0.2.0"


class UwsnakeDeprecationWarning(DeprecationWarning):
    """A form of uwsnake's own API that goes in the next release (a :class:`DeprecationWarning`).

    Every deprecation uwsnake issues about itself has this category, so that it can be told
    from a library's deprecation reached through uwsnake (``-W error::...`` or pytest's
    ``filterwarnings`` can turn exactly these into errors).
    """


def legacy_positionals(
    old_form: str, *, renamed: Mapping[str, str] | None = None, since: str = SINCE
) -> Callable[[Callable], Callable]:
    """Accept a function's earlier positional form, warning that it is deprecated.

    Parameters
    ----------
    old_form : str
        The earlier positional parameters, comma-separated, e.g. ``"A_m, b_m, c, Ts"``
        (``self`` not included). Those the new form still takes positionally come first.
    renamed : mapping of str to str, optional
        Old keyword name -> new keyword name.
    since : str, optional
        Version in which the old form was deprecated (default :data:`SINCE`).

    Returns
    -------
    callable
        A decorator for the function (or ``__init__``).
    """
    renamed = dict(renamed or {})
    names = [name.strip() for name in old_form.split(",")]

    def decorate(function: Callable) -> Callable:
        owner = function.__qualname__.removesuffix(".__init__")
        kinds = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
        kept = [p for p in inspect.signature(function).parameters.values() if p.kind in kinds]
        n_kept = len(kept) - 1  # without self
        positional = names[n_kept:]

        @functools.wraps(function)
        def wrapper(self, *args, **kwargs):
            old = []
            if len(args) > n_kept:
                extra = args[n_kept:]
                if len(extra) > len(positional):
                    raise TypeError(
                        f"{owner}() takes at most {len(names)} positional arguments "
                        f"({len(args)} given)"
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
                    UwsnakeDeprecationWarning,
                    stacklevel=2,
                )
            return function(self, *args, **kwargs)

        return wrapper

    return decorate
