"""BLAS limited to one thread around small-matrix work (uwsnake.blas)."""

import json
import subprocess
import sys

from threadpoolctl import threadpool_info, threadpool_limits

from uwsnake import blas


def blas_threads() -> set[int]:
    return {pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"}


def test_one_thread_inside_the_previous_count_after():
    with threadpool_limits(limits=2, user_api="blas"):
        assert blas_threads() == {2}
        with blas.one_blas_thread():
            assert blas_threads() == {1}
            with blas.one_blas_thread():  # nested, as run_scenario around simulate
                assert blas_threads() == {1}
            assert blas_threads() == {1}
        assert blas_threads() == {2}


def test_the_controller_is_kept_until_modules_are_imported(monkeypatch):
    with blas.one_blas_thread():
        pass
    kept = blas._CONTROLLER["controller"]
    with blas.one_blas_thread():
        pass
    assert blas._CONTROLLER["controller"] is kept
    monkeypatch.setitem(sys.modules, "uwsnake_test_new_module", object())  # a new import
    with blas.one_blas_thread():
        pass
    assert blas._CONTROLLER["controller"] is not kept


#: In a fresh process (so that the pool forks): the parent runs BLAS on 2 threads, its
#: workers on one from their start, with the thread pools the parent looked up.
WORKERS_ON_ONE_THREAD = """
import json
from threadpoolctl import threadpool_info, threadpool_limits
from uwsnake import blas
from uwsnake.experiments.parallel import Usage, run_parallel


def blas_threads(_):
    return sorted({p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"})


threadpool_limits(limits=2, user_api="blas")
usage = Usage()
workers = run_parallel(blas_threads, [0, 1, 2, 3], workers=2, usage=usage)
print(json.dumps([usage.start_method, workers, blas_threads(0), blas._CONTROLLER["modules"]]))
"""


def test_forked_workers_run_blas_on_one_thread_with_the_parents_lookup():
    done = subprocess.run(
        [sys.executable, "-c", WORKERS_ON_ONE_THREAD], capture_output=True, text=True, check=True
    )
    method, workers, parent, looked_up = json.loads(done.stdout)
    assert method == "fork" and workers == [[1]] * 4
    assert parent == [2] and looked_up > 0  # the parent looked them up before forking
