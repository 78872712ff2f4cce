"""The parallel executor of the sweep and the benchmark: local processes or a Dask cluster.

:func:`run_parallel` returns ``[function(task) for task in tasks]`` computed in this
process (one worker), on a local :class:`concurrent.futures.ProcessPoolExecutor`, or on a
Dask distributed cluster (``scheduler="tcp://host:port"``). The values come back in the
order of the tasks whatever the order they finish in, so a caller whose tasks are
deterministic gets the same list on one core, on all cores and on a cluster.

Local workers are forked when this process runs no other thread (tqdm's idle monitor thread
is stopped first): they start at once, with the modules and compiled kernels this process
has loaded, and limit BLAS to one thread once each. A :class:`Usage` passed in comes back
with the CPU time of the tasks in every process that ran them.

Local workers never outlive the process that started them: each ends itself when its parent
does (on Linux at once, through ``prctl(PR_SET_PDEATHSIG)``; everywhere, within
``PARENT_POLL`` seconds, through a thread that polls :func:`os.getppid`), so a ``kill -9``
of a sweep leaves no worker behind. They ignore Ctrl-C (SIGINT goes to the whole process
group): the parent handles it, and when the tasks stop early (Ctrl-C, an exception, a
raising ``on_result``) it terminates the workers instead of waiting for their tasks.
"""

from __future__ import annotations

import concurrent.futures
import ctypes
import gc
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

from uwsnake.blas import find_thread_pools, one_blas_thread, one_thread_from_now_on
from uwsnake.experiments.dask_client import SchedulerError
from uwsnake.validation import check_integer, check_real

__all__ = [
    "DEFAULT_CONNECT_TIMEOUT",
    "MAX_CONNECT_TIMEOUT",
    "SchedulerError",
    "Usage",
    "check_connect_timeout",
    "check_workers",
    "run_parallel",
]

#: Seconds to wait for a Dask scheduler (and its workers' check) before giving up.
DEFAULT_CONNECT_TIMEOUT = 10.0
#: The longest ``connect_timeout`` accepted [s] (an hour: a cluster that takes longer to
#: start is better waited for outside).
MAX_CONNECT_TIMEOUT = 3600.0
#: Seconds between a worker's checks that its parent still runs.
PARENT_POLL = 0.5
#: Seconds to wait for terminated workers to exit.
STOP_TIMEOUT = 5.0
_PR_SET_PDEATHSIG = 1  # linux/prctl.h

_T = TypeVar("_T")


def check_connect_timeout(seconds: float) -> float:
    """Return ``seconds`` if it is a valid ``connect_timeout``, or raise ValueError.

    Parameters
    ----------
    seconds : float
        Seconds to wait for the scheduler: finite, > 0 and at most
        :data:`MAX_CONNECT_TIMEOUT`.

    Returns
    -------
    float
        ``seconds``, as a float.

    Raises
    ------
    ValueError
        Naming ``connect_timeout`` and the valid range.
    """
    return check_real("connect_timeout", seconds, positive=True, maximum=MAX_CONNECT_TIMEOUT)


def check_workers(workers: int | None) -> int:
    """Return the number of local workers: ``workers``, or :func:`os.cpu_count` for None.

    Parameters
    ----------
    workers : int or None
        Local worker processes, >= 1; None: one per CPU.

    Returns
    -------
    int
        The number of workers.

    Raises
    ------
    ValueError
        Unless ``workers`` is None or an integer >= 1.
    """
    if workers is None:
        return os.cpu_count() or 1
    return check_integer("workers", workers, minimum=1)


def _context(function: Callable):
    # fork (Linux, no other thread): workers start at once with uwsnake imported and the
    # kernels this process loaded. Otherwise forkserver: workers fork from a clean server that
    # imported the function's module once, safe when this process runs threads (a Dask
    # client, ...); else spawn.
    methods = multiprocessing.get_all_start_methods()
    if sys.platform == "linux" and "fork" in methods and _single_threaded():
        return multiprocessing.get_context("fork")
    if "forkserver" in methods:
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload([function.__module__])
        return context
    return multiprocessing.get_context("spawn")


def _single_threaded() -> bool:
    """Whether this is the only thread once tqdm's idle monitor threads are stopped.

    Any tqdm bar (even a disabled one) starts a monitor thread that outlives it; stopping it
    is harmless (the next bar starts another), and it would otherwise keep the workers from
    being forked.
    """
    monitor = sys.modules.get("tqdm._monitor")
    if monitor is not None:
        for thread in threading.enumerate():
            if isinstance(thread, monitor.TMonitor):
                thread.exit()
    return threading.active_count() == 1


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(PARENT_POLL)
        if os.getppid() != parent:  # reparented: the parent is gone
            os._exit(1)


def _exit_with_parent(parent: int | None) -> None:
    """End this process when its parent ends (``parent``: its expected pid, if known)."""
    if sys.platform == "linux":
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):  # no libc prctl: the watchdog thread remains
            pass
    current = os.getppid()
    if parent is not None and current != parent:  # the parent died before the prctl
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(current,), daemon=True).start()


def _init_worker(parent: int | None) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    _exit_with_parent(parent)
    # one worker per core: OpenBLAS's own threads would only spin against the other workers
    # (measured: twice the CPU time of a run for no gain in wall time)
    one_thread_from_now_on()


def _stop(pool: concurrent.futures.ProcessPoolExecutor) -> None:
    """Cancel what has not started and terminate the workers (not waiting for their tasks)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    deadline = time.monotonic() + STOP_TIMEOUT
    for process in processes:
        process.join(max(0.0, deadline - time.monotonic()))


def _timed(function: Callable[[Any], _T], task: object) -> tuple[_T, float]:
    """``(function(task), CPU seconds it took in this process)``."""
    start = time.process_time()
    value = function(task)
    return value, time.process_time() - start


def _in_worker(function: Callable[[Any], _T], task: object) -> tuple[_T, float]:
    one_thread_from_now_on()  # once per process
    return _timed(function, task)


@dataclass
class Usage:
    """What a :func:`run_parallel` call used (filled in by it).

    Attributes
    ----------
    task_cpu_s : float
        CPU seconds of the tasks, added up over the processes that ran them (a worker's
        start-up inside its first task included).
    remote_cpu_s : float
        The part of ``task_cpu_s`` spent outside this process (0 when it ran the tasks).
    workers : int
        Processes that ran the tasks (0 on a Dask cluster: not known here).
    start_method : str
        ``"in-process"``, ``"dask"`` or the local pool's start method (``"fork"``,
        ``"forkserver"``, ``"spawn"``).
    """

    task_cpu_s: float = 0.0
    remote_cpu_s: float = 0.0
    workers: int = 1
    start_method: str = "in-process"


def run_parallel(
    function: Callable[[Any], _T],
    tasks: Sequence[Any],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    on_result: Callable[[int, _T], None] | None = None,
    connect_timeout: float = DEFAULT_CONNECT_TIMEOUT,
    usage: Usage | None = None,
    prepare: Callable[[], object] | None = None,
) -> list[_T]:
    """Return ``[function(task) for task in tasks]``, computed in parallel.

    Parameters
    ----------
    function : callable
        A module-level function (it is pickled by reference).
    tasks : sequence
        Its arguments (picklable).
    workers : int, optional
        Local worker processes; default :func:`os.cpu_count`. With 1, the tasks run in this
        process, one after the other.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:port``); the tasks then run on
        its cluster and ``workers`` is ignored.
    on_result : callable, optional
        ``on_result(position, value)``, called in this process as each task finishes (in
        completion order). If it raises, the remaining tasks are cancelled and the
        exception propagates.
    connect_timeout : float
        Seconds to wait for the scheduler.
    usage : Usage, optional
        Filled in with the CPU time of the tasks in every process, the number of
        processes and how they were started.
    prepare : callable, optional
        ``prepare()``, called once in this process just before local workers are forked
        (not when the tasks run here, on a cluster or in workers that are not forked): what
        every worker would otherwise do once itself (import, load compiled code, fill a
        cache), done once, the forked workers inheriting it.

    Returns
    -------
    list
        The values in the order of ``tasks``.

    Raises
    ------
    ValueError
        For bad ``workers``.
    SchedulerError
        For a scheduler that cannot be reached (naming its address).

    Notes
    -----
    Every worker limits BLAS to one thread once (:mod:`threadpoolctl`), as does this
    process while it runs the tasks itself: the workers are the parallelism. Local workers
    are forked (Linux, when this process runs no other thread once tqdm's idle monitor is
    stopped), so they start at once with what this process imported and compiled; else they
    come from a fork server or are spawned, and then a script that calls this must guard its
    entry point with ``if __name__ == "__main__":``, as for any process pool. The pool lives
    until the last task has finished.
    """
    tasks = list(tasks)
    values: list[Any] = [None] * len(tasks)
    usage = Usage() if usage is None else usage

    def finished(position: int, timed: tuple[_T, float]) -> None:
        value, cpu = timed
        values[position] = value
        usage.task_cpu_s += cpu
        if usage.start_method != "in-process":
            usage.remote_cpu_s += cpu
        if on_result is not None:
            on_result(position, value)

    if not tasks:
        return values
    if scheduler is not None:
        check_connect_timeout(connect_timeout)
        usage.workers, usage.start_method = 0, "dask"
        _run_dask(function, tasks, scheduler, connect_timeout, finished)
        return values
    workers = min(check_workers(workers), len(tasks))
    if workers == 1:
        usage.workers, usage.start_method = 1, "in-process"
        with one_blas_thread():
            for position, task in enumerate(tasks):
                finished(position, _timed(function, task))
        return values
    _run_pool(function, tasks, workers, finished, usage, prepare)
    return values


def _run_pool(
    function: Callable,
    tasks: list,
    workers: int,
    finished: Callable[[int, tuple[Any, float]], None],
    usage: Usage,
    prepare: Callable[[], object] | None,
) -> None:
    context = _context(function)
    if prepare is not None and context.get_start_method() == "fork":
        prepare()
        context = _context(function)  # forked only if prepare left no thread running
    usage.workers, usage.start_method = workers, context.get_start_method()
    parent = None if usage.start_method == "forkserver" else os.getpid()
    pool = concurrent.futures.ProcessPoolExecutor(
        max_workers=workers, mp_context=context, initializer=_init_worker, initargs=(parent,)
    )
    if usage.start_method == "fork":
        find_thread_pools()  # inherited by the workers, which limit BLAS with it at once
    # Python's advice for fork (gc.freeze docs): the parent's objects go to a permanent
    # generation while the workers fork (at the first submit), so the workers' collections do
    # not walk (and copy on write) the numba and numpy objects they inherit
    try:
        gc.freeze()
        try:
            futures = {
                pool.submit(_timed, function, task): position
                for position, task in enumerate(tasks)
            }
        finally:
            gc.unfreeze()
        for future in concurrent.futures.as_completed(futures):
            finished(futures[future], future.result())
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown(wait=True)


def _run_dask(function, tasks, scheduler, timeout, finished) -> None:
    from uwsnake.experiments.dask_client import run_on_cluster

    run_on_cluster(
        function,
        tasks,
        scheduler=scheduler,
        timeout=timeout,
        finished=finished,
        wrapper=_in_worker,
    )
