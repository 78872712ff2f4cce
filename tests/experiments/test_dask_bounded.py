"""Every wait on a Dask cluster is bounded and says what is wrong, in one line (issue 22, class 2).

The peers are started here on 127.0.0.1 and stopped at the end: a TCP peer that answers but is
not a Dask scheduler, a silent listener, a refused port, an unresolvable host, and a real
scheduler whose only worker cannot import uwsnake.
"""

import contextlib
import json
import os
import socket
import subprocess
import sys
import threading
import time

import pytest

from uwsnake.cli import main
from uwsnake.experiments import load_scenario
from uwsnake.experiments.parallel import SchedulerError, run_parallel
from uwsnake.experiments.sweep import run_sweep

TIMEOUT = 1.5
#: Seconds beyond the connect timeout a failure may take (diagnosis, Dask's own start-up).
SLACK = 6.0


def short():
    return load_scenario("paper-case1").with_overrides({"duration": 0.2})


class Peer:
    """A TCP listener on 127.0.0.1: ``reply`` bytes to each connection then close, or silent."""

    def __init__(self, reply: bytes | None):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.sock.settimeout(0.2)
        self.address = f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"
        self.reply, self.held, self.running = reply, [], True
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self):
        while self.running:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                continue
            if self.reply is None:
                self.held.append(conn)  # silent: keep it open, say nothing
            else:
                conn.sendall(self.reply)
                conn.close()

    def stop(self):
        self.running = False
        self.thread.join(2)
        for conn in self.held:
            conn.close()
        self.sock.close()


def _refused_address():
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return f"tcp://127.0.0.1:{sock.getsockname()[1]}"


@pytest.mark.parametrize(
    ("peer", "says"),
    [
        (b"HTTP/1.0 400 Bad Request\r\n\r\n", "not a Dask scheduler"),
        (None, "sends nothing (a silent listener"),
        ("refused", "connection refused"),
        ("unresolvable", "cannot be resolved"),
    ],
)
def test_a_bad_peer_ends_in_bounded_time_saying_which(peer, says):
    server = Peer(peer) if peer is None or isinstance(peer, bytes) else None
    address = {
        "refused": _refused_address,
        "unresolvable": lambda: "tcp://no-such-host.invalid:8786",
    }.get(peer, lambda: server.address)()
    start = time.monotonic()
    try:
        with pytest.raises(SchedulerError) as info:
            run_sweep(short(), 1, scheduler=address, connect_timeout=TIMEOUT)
    finally:
        if server is not None:
            server.stop()
    assert time.monotonic() - start < TIMEOUT + SLACK
    message = str(info.value)
    assert says in message and address in message and "\n" not in message


@pytest.mark.parametrize("value", [-1.0, float("nan"), 1e9, 0.0])
def test_connect_timeout_is_validated(value, capsys):
    with pytest.raises(ValueError, match="connect_timeout"):
        run_parallel(abs, [1], scheduler="tcp://127.0.0.1:1", connect_timeout=value)
    for command in (["sweep", "paper-case1", "--samples", "1"], ["benchmark"]):
        with pytest.raises(SystemExit) as status:  # argparse refuses it, exit status 2
            main([*command, "--connect-timeout", str(value)])
        assert status.value.code == 2
        assert f"connect_timeout={value!r}" in capsys.readouterr().err


_NO_UWSNAKE_WORKER = (
    "import sys; sys.modules['uwsnake'] = None; "  # import uwsnake fails on this worker
    "from distributed.cli.dask_worker import main; sys.argv[0] = 'dask-worker'; main()"
)


def _stop(process):
    """End a helper process: SIGTERM, then SIGKILL if it has not exited in 10 s.

    A worker that is compiling numba kernels (a cold cache) handles SIGTERM only when the
    compilation returns.
    """
    process.terminate()
    try:
        process.wait(10)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


@contextlib.contextmanager
def scheduler_process(tmp_path):
    """A Dask scheduler in its own process on 127.0.0.1 (no worker); its address."""
    info = tmp_path / "scheduler.json"
    process = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1"]
        + ["--port", "0", "--no-dashboard", "--scheduler-file", str(info)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 30
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.1)  # the file is written whole, then the scheduler listens
        yield json.loads(info.read_text())["address"]
    finally:
        _stop(process)


def test_a_worker_without_uwsnake_is_named_before_the_first_task(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    with scheduler_process(tmp_path) as address:
        worker = subprocess.Popen(
            [sys.executable, "-c", _NO_UWSNAKE_WORKER, address]
            + ["--nthreads", "1", "--no-nanny", "--no-dashboard"],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:
            start = time.monotonic()
            with pytest.raises(SchedulerError) as info:
                run_sweep(short(), 1, scheduler=address, connect_timeout=20.0)
            assert time.monotonic() - start < 20.0 + SLACK
            message = str(info.value)
            assert "cannot import uwsnake" in message and "Dask worker tcp://" in message
            assert "\n" not in message
        finally:
            _stop(worker)


def test_a_scheduler_without_workers_ends_in_bounded_time(tmp_path):
    with scheduler_process(tmp_path) as address:
        start = time.monotonic()
        with pytest.raises(SchedulerError, match="has no worker after 1.5 s"):
            run_sweep(short(), 1, scheduler=address, connect_timeout=TIMEOUT)
        assert time.monotonic() - start < TIMEOUT + SLACK


def test_a_worker_without_uwsnake_that_joins_later_gets_no_task_and_is_named(tmp_path):
    bare = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    with scheduler_process(tmp_path) as address:
        options = [address, "--nthreads", "1", "--no-nanny", "--no-dashboard"]
        good = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", *options],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        late = subprocess.Popen(  # joins once the sweep's first tasks run
            [sys.executable, "-c", "import time; time.sleep(3); " + _NO_UWSNAKE_WORKER, *options],
            env=bare,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:
            start = time.monotonic()
            with pytest.raises(SchedulerError, match="cannot import uwsnake") as info:
                # far more work than the test waits for: it ends at the late joiner's check
                run_sweep(
                    short().with_overrides({"duration": 10.0}),
                    5000,
                    scheduler=address,
                    batch_size=5,
                    connect_timeout=20.0,
                )
            assert time.monotonic() - start < 30
            assert "Dask worker tcp://" in str(info.value)
        finally:
            for process in (late, good):
                process.terminate()
                process.wait(10)
