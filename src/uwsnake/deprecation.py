"""Deprecation shims: a public signature that changes keeps its old form for one release.

:func:`keyword_only_after` wraps a function whose trailing arguments became keyword-only (the
convention: keyword-only after the first two) so that a call in the former positional form
still works, with a :class:`DeprecationWarning` naming the arguments to pass by keyword.
:class:`UwsnakeDeprecationWarning` is the category of every deprecation uwsnake issues about
its own API (``warnings.filterwarnings("error", category=UwsnakeDeprecationWarning)`` finds a
program's calls of forms that go in the next release, and nothing of other libraries).
"""

from __future__ import annotations

import functools
import inspect
import warnings
from collections.abc import Callable
from typing import Any, TypeVar

from uwsnake._deprecation import UwsnakeDeprecationWarning

__all__ = ["UwsnakeDeprecationWarning", "keyword_only_after"]

F = TypeVar("F", bound=Callable[..., Any])


def keyword_only_after(function: F) -> F:
    """Accept the former positional form of ``function``'s keyword-only arguments.

    ``function`` is declared in its new form (``def f(a, b, *, c, d)``); a call that passes
    more positional arguments than it takes (``f(1, 2, 3)``) binds the extra ones to the
    keyword-only arguments in declaration order, which was the former positional order, and
    warns. ``inspect.signature`` of the result is the new signature.

    Parameters
    ----------
    function : callable
        The function (or method, or ``__init__``) in its new, keyword-only form.

    Returns
    -------
    callable
        The wrapped function.
    """
    parameters = inspect.signature(function).parameters.values()
    positional = sum(p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) for p in parameters)
    keywords = [p.name for p in parameters if p.kind is p.KEYWORD_ONLY]
    name = function.__qualname__

    @functools.wraps(function)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        if len(args) > positional:
            extra = args[positional:]
            if len(extra) > len(keywords):
                raise TypeError(
                    f"{name}() takes {positional + len(keywords)} arguments; "
                    f"{len(args)} were given positionally"
                )
            names = keywords[: len(extra)]
            twice = sorted(set(names) & set(kwargs))
            if twice:
                raise TypeError(f"{name}() got multiple values for {', '.join(twice)}")
            warnings.warn(
                f"{name}(): passing {', '.join(names)} by position is deprecated; pass "
                f"{'it' if len(names) == 1 else 'them'} by keyword",
                UwsnakeDeprecationWarning,
                stacklevel=2,
            )
            kwargs.update(zip(names, extra, strict=True))
            args = args[:positional]
        return function(*args, **kwargs)

    return wrapper  # type: ignore[return-value]
