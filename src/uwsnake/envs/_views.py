"""Borrowed row views for the env's compiled step: ``row_of(array, b)`` without reference counts.

numba gives every view (``states[b]``) and every array argument of a call a reference to
its parent's memory, counted with atomic instructions (``NRT_incref``/``NRT_decref``); in the
vector env's per-robot loops they were 60 % of the step's cost outside the plants (23 counts
per robot and step, ``perf`` samples on the compiled code). :func:`row_of` is ``array[b]``
as a view that owns no reference (its meminfo is null, which numba's counting skips without
an atomic): valid while ``array`` is, which the step's loops guarantee (the parents are the
step's own arguments). The numbers are those of ``array[b]``: the same memory.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import make_array

# compiled into its callers: the import marks the module for the cache key (uwsnake._compiled)
from uwsnake._compiled import borrowed_array, njit  # noqa: F401

__all__ = ["borrowed", "row_of", "stack_vector"]


def _typed_row_of(typingctx: Any, array: Any, index: Any) -> tuple[Any, Any] | None:
    """``array[index]`` of a C-contiguous array of 2 or more dimensions, borrowed (module doc)."""
    if not isinstance(array, types.Array) or array.ndim < 2 or array.layout != "C":
        return None  # numba reports the unsupported types
    if not isinstance(index, types.Integer):
        return None
    row_type = types.Array(array.dtype, array.ndim - 1, "C")

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        source = make_array(signature.args[0])(context, builder, args[0])
        shapes = cgutils.unpack_tuple(builder, source.shape)
        strides = cgutils.unpack_tuple(builder, source.strides)
        index = context.cast(builder, args[1], signature.args[1], types.intp)
        offset = builder.mul(index, strides[0])  # bytes
        data = builder.bitcast(source.data, cgutils.voidptr_t)
        data = builder.bitcast(builder.gep(data, [offset]), source.data.type)
        return borrowed_array(context, builder, row_type, data, shapes[1:], strides[1:])

    return row_type(array, index), codegen


# numba's intrinsic decorator is untyped: the callers see the compiled call's signature
row_of: Callable[[Any, int], Any] = intrinsic(_typed_row_of)


def _typed_borrowed(typingctx: Any, array: Any) -> tuple[Any, Any] | None:
    """``array`` itself as a view that owns no reference (module doc)."""
    if not isinstance(array, types.Array):
        return None

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        source = make_array(signature.args[0])(context, builder, args[0])
        shape = cgutils.unpack_tuple(builder, source.shape)
        strides = cgutils.unpack_tuple(builder, source.strides)
        return borrowed_array(context, builder, signature.return_type, source.data, shape, strides)

    return array(array), codegen


borrowed: Callable[[Any], Any] = intrinsic(_typed_borrowed)


def _typed_stack_vector(typingctx: Any, count: Any) -> tuple[Any, Any] | None:
    """A (count,) float64 array on the caller's stack (uninitialised, freed on return).

    It owns no reference (module doc); call it outside loops.
    """
    if not isinstance(count, types.Integer):
        return None
    vector_type = types.Array(types.float64, 1, "C")

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        length = context.cast(builder, args[0], signature.args[0], types.intp)
        itemsize = context.get_constant(types.intp, 8)
        data = builder.alloca(context.get_value_type(types.float64), size=length)
        return borrowed_array(context, builder, vector_type, data, [length], [itemsize])

    return vector_type(count), codegen


stack_vector: Callable[[int], Any] = intrinsic(_typed_stack_vector)
