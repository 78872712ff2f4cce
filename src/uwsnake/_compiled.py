"""numba compilation for uwsnake: one on-disk cache, chosen by the package, keyed on its sources.

numba's own cache sits next to each source file and does not notice when a cached function's
callees in another file change (the compiled loop inlines the model kernel and the actuator
stage), so an edited kernel could silently run stale code. uwsnake therefore compiles every
kernel through :func:`njit`, which caches in one directory per version of the compiled
sources: ``<base>/numba-<hash>``, where ``<base>`` is ``$NUMBA_CACHE_DIR/uwsnake`` if set,
else ``$XDG_CACHE_HOME/uwsnake`` or ``~/.cache/uwsnake``, and ``<hash>`` covers every module of
the package that compiles with :func:`njit`. The same cache serves the CLI, ``make`` and
``python -c``; other numba users' caches are left where they were.

A kernel found in the cache is loaded without numba's refresh of its typing and target
contexts (:class:`_KernelCache`), which numba does before every cache lookup and which costs
more than the load (0.15 s of CPU in a new process): a loaded kernel is machine code that
needs only numba's runtime, and numba refreshes the contexts itself before it compiles or
lowers anything.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
from collections.abc import Callable, Iterator
from functools import cache
from pathlib import Path
from typing import Any, TypeVar, overload

import numba
from numba.core import cgutils, types
from numba.core.caching import FunctionCache
from numba.core.runtime import rtsys
from numba.np.arrayobj import make_array, populate_array

__all__ = ["cache_directory", "njit"]

_PACKAGE = Path(__file__).resolve().parent
#: A module that compiles with :func:`njit` imports it so (the line the cache key looks for).
_MARKER = re.compile(rb"^from uwsnake\._compiled import [\w, ]*\bnjit\b", re.MULTILINE)


@cache
def cache_directory() -> Path:
    """The package's numba cache directory for the current compiled sources (module doc)."""
    digest = hashlib.sha256()
    for path in sorted(_PACKAGE.rglob("*.py")):
        text = path.read_bytes()
        if path == _PACKAGE / "_compiled.py" or _MARKER.search(text):  # and its own helpers
            digest.update(path.relative_to(_PACKAGE).as_posix().encode() + b"\0" + text)
    base = os.environ.get("NUMBA_CACHE_DIR")
    if base:
        root = Path(base) / "uwsnake"
    else:
        root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "uwsnake"
    return root / f"numba-{digest.hexdigest()[:16]}"


@contextlib.contextmanager
def _cache_in(directory: Path) -> Iterator[None]:
    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(directory)
    try:
        yield
    finally:
        numba.config.CACHE_DIR = previous


class _KernelCache(FunctionCache):
    """numba's cache of one function, its lookups without a refresh of numba's contexts.

    ``FunctionCache.load_overload`` refreshes the target context first: it imports some 40
    numba modules and installs their typing and lowering registries (about 4500
    implementations), which a kernel rebuilt from its cached machine code does not use. Only
    numba's runtime (NRT), which that code calls, is initialised here. A lookup that misses
    compiles through numba's pipeline, which refreshes both contexts itself (``CompilerBase``),
    as does a lowering that meets a function the context does not know yet
    (``BaseContext.get_function``).
    """

    def load_overload(self, sig, target_context):
        """The cached compilation of ``sig``, or None (as ``FunctionCache``'s)."""
        rtsys.initialize(target_context)
        with self._guard_against_spurious_io_errors():
            return self._load_overload(sig, target_context)


#: The lighter lookups use two private methods of numba's FunctionCache (numba 0.68 has
#: them); a numba without them keeps its own cache class (slower lookups, same kernels).
_LIGHT_LOOKUPS = all(
    hasattr(FunctionCache, name)
    for name in ("_load_overload", "_guard_against_spurious_io_errors")
)

_F = TypeVar("_F", bound=Callable[..., Any])


@overload
def njit(function: _F, /) -> _F: ...


@overload
def njit(*, slp: bool = ..., **kwargs: Any) -> Callable[[_F], _F]: ...


def njit(*args: Any, slp: bool = False, **kwargs: Any) -> Any:
    """``numba.njit`` with ``cache=True`` in :func:`cache_directory` (same arguments).

    Parameters
    ----------
    *args : callable, optional
        The function, when used as ``@njit`` without arguments.
    slp : bool, optional
        Compile with LLVM's straight-line (SLP) vectoriser, which numba leaves off by
        default: the lane kernels (``models/_lane_kernel.py``) need it to pack the unrolled
        runs of a block into vector registers. It changes no rounding (no fastmath): the
        same operations, several at a time. Default False.
    **kwargs
        ``numba.njit``'s options.

    Returns
    -------
    callable
        The compiled function, or a decorator that compiles one (typed as the function: a
        checker sees its Python signature).
    """
    kwargs.setdefault("cache", True)
    decorator = numba.njit(**kwargs)

    def compile_cached(function: Any) -> Any:
        with _cache_in(cache_directory()):  # numba picks the cache location here
            dispatcher = decorator(function)
        if type(getattr(dispatcher, "_cache", None)) is FunctionCache and _LIGHT_LOOKUPS:
            dispatcher._cache.__class__ = _KernelCache
        if slp:
            _compile_with_slp(dispatcher)
        return dispatcher

    if args and callable(args[0]):
        return compile_cached(args[0])
    return compile_cached


def _compile_with_slp(dispatcher) -> None:
    """Make ``dispatcher`` compile its specialisations with numba's SLP vectoriser on."""
    compile_one = dispatcher.compile

    def compile_vectorised(signature):
        previous = numba.config.SLP_VECTORIZE
        numba.config.SLP_VECTORIZE = 1
        try:
            return compile_one(signature)
        finally:
            numba.config.SLP_VECTORIZE = previous

    dispatcher.compile = compile_vectorised


def borrowed_array(
    context: Any, builder: Any, array_type: Any, data: Any, shape: list, strides: list
) -> Any:
    """An array of ``array_type`` over memory it does not own, for numba intrinsics.

    It carries no reference count (no meminfo): ``data`` must outlive it (the caller's
    stack, another array's buffer, a symbol's memory).

    Parameters
    ----------
    context, builder : numba's target context and LLVM IR builder
        Those the intrinsic's code generator receives.
    array_type : numba.types.Array
        The array's type.
    data : llvmlite value
        Pointer to its first element.
    shape, strides : list of llvmlite values
        Its extent and its steps in bytes along each dimension (``intp``).

    Returns
    -------
    llvmlite value
        The array's value, to return from the code generator.
    """
    item = context.get_abi_sizeof(context.get_data_type(array_type.dtype))
    array = make_array(array_type)(context, builder)
    populate_array(
        array,
        data=data,
        shape=cgutils.pack_array(builder, shape),
        strides=cgutils.pack_array(builder, strides),
        itemsize=context.get_constant(types.intp, item),
        meminfo=None,
    )
    return array._getvalue()
