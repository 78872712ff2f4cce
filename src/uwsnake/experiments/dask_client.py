"""The Dask side of :func:`uwsnake.experiments.parallel.run_parallel`: bounded, checked, fail-fast.

Every wait ends within the connect timeout (plus a few seconds of diagnosis):

- the connection (:func:`connect`): when :class:`distributed.Client` fails, :func:`diagnose`
  says which it was: an unresolvable host, a refused port, a listener that accepts TCP but
  says nothing (a Dask scheduler speaks first), or a peer that answers but not as a Dask
  scheduler;
- the workers (:func:`check_workers_of`): at least one within the timeout, and each imports
  uwsnake at this process's version, and numpy and numba at this process's versions (a worker
  without them would leave its tasks waiting for ever); workers that join later are checked
  the same way while the tasks run (every :data:`WATCH_PERIOD` seconds), and a failing one
  stops the run naming it and what it lacks.

The check runs a function sent by value (its module is not importable on the workers), so it
answers even where uwsnake cannot be imported. The scheduler is trusted: Dask moves pickles.
"""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable

__all__ = [
    "WATCH_PERIOD",
    "SchedulerError",
    "check_workers_of",
    "connect",
    "diagnose",
    "run_on_cluster",
]

#: Seconds between the checks for workers that joined during the run.
WATCH_PERIOD = 1.0
#: Seconds between looks for finished tasks.
POLL = 0.01
#: Tasks kept submitted per thread of the checked workers.
IN_FLIGHT = 2
#: Longest diagnosis of a failed connection [s] (on top of the connect timeout).
DIAGNOSIS_TIMEOUT = 2.0
#: What a worker must import, at this process's version.
REQUIRED = ("uwsnake", "numpy", "numba")


class SchedulerError(ValueError):
    """The Dask cluster cannot run the tasks (the message names the address or the worker)."""


_PROBE_SOURCE = """
def probe(names):
    found = {}
    for name in names:
        try:
            module = __import__(name)
            found[name] = str(getattr(module, "__version__", "unknown"))
        except BaseException as error:
            found[name] = None
            found[name + ":error"] = type(error).__name__ + ": " + str(error)
    return found
"""


def _probe() -> Callable:
    """The check run on every worker, made here so that it is pickled by value."""
    namespace: dict = {"__name__": "uwsnake_worker_probe"}  # not importable: sent by value
    exec(compile(_PROBE_SOURCE, "<uwsnake worker check>", "exec"), namespace)  # noqa: S102
    return namespace["probe"]


def _expected() -> dict:
    import numba
    import numpy

    import uwsnake

    return {"uwsnake": uwsnake.__version__, "numpy": numpy.__version__, "numba": numba.__version__}


def diagnose(address: str, seconds: float = DIAGNOSIS_TIMEOUT) -> str:
    """Why ``address`` is not a reachable Dask scheduler (one phrase), within ``seconds``.

    Parameters
    ----------
    address : str
        ``tcp://host:port`` (or ``tls://``).
    seconds : float
        Longest wait for the host, the connection and the peer's first bytes [s].

    Returns
    -------
    str
        E.g. ``"host 'x' cannot be resolved"``, ``"nothing listens there (connection
        refused)"``, ``"the peer accepts TCP but sends nothing (a silent listener, not a Dask
        scheduler)"``, ``"the peer is not a Dask scheduler (it sent b'HTTP/1.0 ...')"``.
    """
    scheme, _, rest = address.partition("://")
    if not rest or scheme not in ("tcp", "tls"):
        return "not a tcp://host:port address"
    host, _, port = rest.rpartition(":")
    host = host.strip("[]")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        return "not a tcp://host:port address (no valid port)"
    try:
        infos = socket.getaddrinfo(host, int(port), type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError):
        return f"host {host!r} cannot be resolved"
    family, kind, proto, _, where = infos[0]
    with socket.socket(family, kind, proto) as sock:
        sock.settimeout(seconds)
        try:
            sock.connect(where)
        except ConnectionRefusedError:
            return "nothing listens there (connection refused)"
        except TimeoutError:
            return f"no answer to the TCP connection within {seconds:g} s (filtered or down)"
        except OSError as error:
            return f"the connection fails: {error.strerror or error}"
        try:
            first = sock.recv(64)
        except TimeoutError:
            return (
                "the peer accepts TCP but sends nothing (a silent listener, not a Dask scheduler)"
            )
        except OSError as error:
            return (
                f"the peer drops the connection ({error.strerror or error}): not a Dask scheduler"
            )
    if not first:
        return "the peer closes the connection at once: not a Dask scheduler"
    if _dask_frames(first):
        return (
            "the scheduler answers but the connection was not made in time (a busy "
            "scheduler, or another version of distributed)"
        )
    return f"the peer is not a Dask scheduler (it sent {first[:24]!r})"


def _dask_frames(first: bytes) -> bool:
    """Whether ``first`` starts as a Dask TCP message: its length, then its frame count."""
    if len(first) < 16:
        return False
    total, count = int.from_bytes(first[:8], "little"), int.from_bytes(first[8:16], "little")
    return 0 < count < 1 << 20 and 8 * (count + 1) <= total < 1 << 40


def connect(scheduler: str, timeout: float):
    """A :class:`distributed.Client` of ``scheduler``, or :class:`SchedulerError` in one line.

    Parameters
    ----------
    scheduler : str
        The scheduler's address.
    timeout : float
        Seconds to wait for it.

    Returns
    -------
    distributed.Client
        A client connected to ``scheduler`` (not set as the default client).

    Raises
    ------
    SchedulerError
        If dask.distributed is not installed or the scheduler does not answer in time.
    """
    try:
        from distributed import Client
    except ImportError:
        raise SchedulerError(
            f"--scheduler {scheduler!r} needs dask.distributed: pip install 'uwsnake[distributed]'"
        ) from None
    try:  # bounded here: a silent listener holds Client(..., timeout=...) for ever
        return _bounded(
            lambda: Client(scheduler, timeout=timeout, set_as_default=False),
            timeout + 1.0,
            "connect",
        )
    except SchedulerError:
        why = diagnose(scheduler, min(DIAGNOSIS_TIMEOUT, timeout))
        raise SchedulerError(
            f"cannot connect to the Dask scheduler {scheduler!r} within {timeout:g} s: {why}"
        ) from None


def _bounded(call: Callable, seconds: float, what: str):
    """``call()`` in a daemon thread, or :class:`SchedulerError` after ``seconds``."""
    outcome: dict = {}

    def target() -> None:
        try:
            outcome["value"] = call()
        except BaseException as error:  # reported in the caller's thread
            outcome["error"] = error

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(seconds)
    if thread.is_alive():
        raise SchedulerError(f"{what}: no answer within {seconds:g} s")
    if "error" in outcome:
        error = outcome["error"]
        raise SchedulerError(f"{what}: {type(error).__name__}: {error}") from None
    return outcome["value"]


def _problems(address: str, found: object, expected: dict) -> str | None:
    """What worker ``address`` lacks (None if nothing), from its check's answer."""
    if not isinstance(found, dict):
        return f"its check failed ({found!r})"
    for name, version in expected.items():
        if found.get(name) is None:
            return f"it cannot import {name} ({found.get(name + ':error', 'not found')})"
        if found[name] != version:
            return f"it has {name} {found[name]}, this process {version}"
    return None


def check_workers_of(client, timeout: float, *, addresses: list[str] | None = None) -> set[str]:
    """Check that the workers can run uwsnake's tasks; return the addresses checked.

    Parameters
    ----------
    client : distributed.Client
        A connected client.
    timeout : float
        Seconds to wait for a first worker and for the workers' answers.
    addresses : list of str, optional
        Keyword-only. Only these workers (default: every worker, after waiting for at least one).

    Returns
    -------
    set of str
        The addresses of the workers checked (empty if ``addresses`` is empty).

    Raises
    ------
    SchedulerError
        Naming the worker and what it lacks, or that no worker came or answered in time.
    """
    scheduler = client.scheduler.address
    if addresses is None:
        try:
            _bounded(lambda: client.wait_for_workers(1, timeout=timeout), timeout + 1.0, "wait")
        except SchedulerError:
            raise SchedulerError(
                f"the Dask scheduler {scheduler!r} has no worker after {timeout:g} s "
                "(start one: dask worker " + scheduler + ")"
            ) from None
        addresses = sorted(client.nthreads())
    if not addresses:
        return set()
    answers = _bounded(
        lambda: client.run(_probe(), list(REQUIRED), workers=addresses, on_error="return"),
        timeout,
        f"the check of the workers of {scheduler!r}",
    )
    expected = _expected()
    for address in addresses:
        problem = _problems(address, answers.get(address, "no answer"), expected)
        if problem is not None:
            raise SchedulerError(
                f"Dask worker {address} of {scheduler!r} cannot run uwsnake: {problem}; "
                "install the same uwsnake (pip install 'uwsnake[distributed]') on every worker"
            )
    return set(addresses)


class _Feed:
    """The tasks of a run, submitted a few per thread at a time to checked workers only.

    A task is pinned to the workers checked when it is submitted (``allow_other_workers``
    False), so a worker that joins later gets none before it passes the check; the queue
    keeps :data:`IN_FLIGHT` tasks per thread of the checked workers so that it does, then.
    """

    def __init__(self, client, tasks: list, submit: Callable) -> None:
        from distributed import as_completed

        self.client, self.submit = client, submit
        self.queue = list(enumerate(tasks))[::-1]  # popped from the end, in order
        self.positions: dict = {}
        self.futures: list = []
        self.running = as_completed([], loop=client.loop)

    def top_up(self, checked: dict) -> None:
        """Submit tasks until ``IN_FLIGHT`` per thread of ``checked`` are pending or queued."""
        target = IN_FLIGHT * max(1, sum(checked.values()))
        while self.queue and len(self.positions) < target:
            position, task = self.queue.pop()
            future = self.submit(task, sorted(checked))
            self.positions[future.key] = position
            self.futures.append(future)
            self.running.add(future)

    def done(self) -> list[tuple[int, object]]:
        """The tasks finished since the last call, as ``(position, value)``."""
        if not self.running.has_ready():
            return []
        ended = self.running.next_batch(block=False)
        return [(self.positions.pop(future.key), future.result()) for future in ended]

    @property
    def finished(self) -> bool:
        """Whether every task has ended."""
        return not self.queue and not self.positions


def run_on_cluster(
    function: Callable,
    tasks: list,
    *,
    scheduler: str,
    timeout: float,
    finished: Callable[[int, object], None],
    wrapper: Callable,
) -> None:
    """Run ``wrapper(function, task)`` of every task on the cluster; ``finished`` as each ends.

    Only checked workers get tasks (:class:`_Feed`); the workers are looked at every
    :data:`WATCH_PERIOD` seconds: a new one is checked (a failing one stops the run naming
    it), and when no checked worker is left for ``timeout`` seconds the run stops too.

    Parameters
    ----------
    function : callable
        The task function (module-level).
    tasks : list
        Its arguments.
    scheduler : str
        Keyword-only. The scheduler's address.
    timeout : float
        Connect timeout [s] (also for the workers' check).
    finished : callable
        ``finished(position, value)`` in this process, in completion order.
    wrapper : callable
        What runs on a worker: ``wrapper(function, task)``.
    """
    client = connect(scheduler, timeout)
    feed = None
    try:
        threads = client.nthreads()
        checked = {a: threads.get(a, 1) for a in check_workers_of(client, timeout)}

        def submit(task, workers):
            return client.submit(
                wrapper, function, task, pure=False, workers=workers, allow_other_workers=False
            )

        feed = _Feed(client, tasks, submit)
        feed.top_up(checked)
        watched = alone_since = time.monotonic()
        while not feed.finished:
            ended = feed.done()
            for position, value in ended:
                finished(position, value)
            if ended:
                feed.top_up(checked)
            else:
                time.sleep(POLL)
            if time.monotonic() - watched > WATCH_PERIOD:
                watched = time.monotonic()
                present = client.nthreads()
                joined = sorted(set(present) - set(checked))
                if joined:  # late joiners: the same check before they get a task
                    for address in check_workers_of(client, timeout, addresses=joined):
                        checked[address] = present[address]
                checked = {a: n for a, n in checked.items() if a in present}
                if checked:
                    alone_since = watched
                    feed.top_up(checked)
                elif watched - alone_since > timeout:
                    raise SchedulerError(
                        f"the Dask scheduler {scheduler!r} has had no checked worker for "
                        f"{timeout:g} s; {len(feed.positions) + len(feed.queue)} tasks wait"
                    )
    finally:
        if feed is not None and feed.futures:
            client.cancel(feed.futures)
        client.close()
