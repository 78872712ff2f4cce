"""``uwsnake sweep`` and ``run`` start OpenBLAS with one thread: their processes use one each."""

import os
import subprocess
import sys

import pytest

from uwsnake.cli import _BLAS_THREAD_VARIABLES, _one_blas_thread_for


@pytest.fixture
def no_thread_choice(monkeypatch):
    """No variable chooses BLAS threads (each restored after the test)."""
    for name in _BLAS_THREAD_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    return monkeypatch


@pytest.mark.parametrize(
    "argv", [["sweep", "paper-case1", "--samples", "4"], ["run", "paper-case1", "--no-plots"]]
)
def test_a_sweep_or_a_run_asks_for_one_openblas_thread(no_thread_choice, argv):
    _one_blas_thread_for(argv)
    assert os.environ["OPENBLAS_NUM_THREADS"] == "1"


@pytest.mark.parametrize("argv", [["list"], ["--version"], []])
def test_other_commands_keep_openblas_default(no_thread_choice, argv):
    _one_blas_thread_for(argv)
    assert "OPENBLAS_NUM_THREADS" not in os.environ


@pytest.mark.parametrize("name", _BLAS_THREAD_VARIABLES)
def test_a_count_the_environment_chose_is_kept(no_thread_choice, name):
    no_thread_choice.setenv(name, "2")
    _one_blas_thread_for(["sweep", "paper-case1"])
    assert os.environ[name] == "2"
    assert name == "OPENBLAS_NUM_THREADS" or "OPENBLAS_NUM_THREADS" not in os.environ


@pytest.mark.slow  # a new process importing numpy and scipy (~1-2 s)
def test_the_sweep_command_loads_openblas_with_one_thread():
    # `uwsnake sweep --help` imports the command (numpy, scipy.linalg) and exits
    code = (
        "import os, sys\n"
        "for name in ('OPENBLAS_NUM_THREADS', 'GOTO_NUM_THREADS', 'OMP_NUM_THREADS'):\n"
        "    os.environ.pop(name, None)\n"
        "sys.argv = ['uwsnake', 'sweep', '--help']\n"
        "from uwsnake.cli import console\n"
        "try:\n"
        "    console()\n"
        "except SystemExit:\n"
        "    pass\n"
        "from threadpoolctl import threadpool_info\n"
        "pools = [p for p in threadpool_info() if p['internal_api'] == 'openblas']\n"
        "print('RESULT', len(pools), max(p['num_threads'] for p in pools), file=sys.stderr)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    line = next(line for line in done.stderr.splitlines() if line.startswith("RESULT"))
    loaded, most = map(int, line.split()[1:])
    assert loaded >= 1  # numpy's OpenBLAS at least (scipy's own copy too, with wheels)
    assert most == 1
