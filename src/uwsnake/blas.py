"""BLAS limited to one thread around small-matrix work, at a cost that a short run can pay.

uwsnake's matrices are small (at most a few hundred rows): OpenBLAS's threads only spin on
them (measured 1.33x the CPU time of a run, twice in a sweep's workers). ``threadpoolctl``
limits them, but ``threadpool_limits()`` looks up the loaded libraries on every call (about
1 ms, 5-15 % of a 10 s paper-case run); :func:`one_blas_thread` keeps the
:class:`threadpoolctl.ThreadpoolController` that lookup builds and builds it again only when
modules have been imported since (a new module may have loaded another BLAS).
"""

from __future__ import annotations

import sys
from contextlib import AbstractContextManager
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from threadpoolctl import ThreadpoolController

__all__ = ["find_thread_pools", "one_blas_thread", "one_thread_from_now_on"]

_CONTROLLER: dict[str, Any] = {"modules": -1, "controller": None, "for_good": False}


def find_thread_pools() -> ThreadpoolController:
    """The kept :class:`threadpoolctl.ThreadpoolController`, looked up again if need be.

    A process that forks workers calls it first: they inherit the lookup (in a fresh worker
    it costs 12-40 ms, importing threadpoolctl and touching the parent's pages; 5 ms here).

    Returns
    -------
    threadpoolctl.ThreadpoolController
        The controller of the thread pools the process has loaded (looked up again when
        modules were imported since the last lookup).
    """
    if _CONTROLLER["modules"] != len(sys.modules):
        from threadpoolctl import ThreadpoolController

        _CONTROLLER["controller"] = ThreadpoolController()
        _CONTROLLER["modules"] = len(sys.modules)
    return _CONTROLLER["controller"]


def one_blas_thread() -> AbstractContextManager[object]:
    """A context manager within which BLAS uses one thread (restored on exit).

    Returns
    -------
    threadpoolctl.ThreadpoolLimiter
        The limiter; use it in a ``with`` statement.
    """
    return find_thread_pools().limit(limits=1, user_api="blas")


def one_thread_from_now_on() -> None:
    """Limit BLAS and OpenMP to one thread for the rest of this process (a worker's start).

    With the lookup of :func:`find_thread_pools` that the process forked with, if any (what
    the parent imported between that lookup and the fork loaded no library); later calls do
    nothing.
    """
    if _CONTROLLER["for_good"]:
        return
    if _CONTROLLER["controller"] is None:
        find_thread_pools()
    _CONTROLLER["modules"] = len(sys.modules)
    _CONTROLLER["controller"].limit(limits=1)
    _CONTROLLER["for_good"] = True
