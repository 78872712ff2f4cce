"""A kernel found in uwsnake's cache loads without numba's context refresh, and numba still
compiles what it has not seen after such a load."""

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

PROBE = """
import math

import numpy as np

from uwsnake._compiled import njit


@njit
def sines_norm(x):
    total = 0.0
    for value in x:
        total += math.sin(value) ** 2
    return math.sqrt(total)
"""

RUN = """
import json, sys
import numba
import numpy as np
from probe_kernels import sines_norm

x = np.linspace(0.0, 3.0, 7)
value = sines_norm(x)
hits = sum(sines_norm.stats.cache_hits.values())
linalg_before = "numba.np.linalg" in sys.modules  # loaded by numba's refresh only


@numba.njit
def fresh(a):  # compiled here, after the load: lowers numpy's linalg and math
    return np.linalg.norm(np.sin(a))


print(json.dumps({
    "value": value.hex(), "hits": hits, "linalg_before": linalg_before,
    "fresh": float(fresh(x)), "cache": type(sines_norm._cache).__name__,
}))
"""


@pytest.mark.slow  # two new processes, one compiling (~3-6 s)
def test_a_cached_kernel_loads_without_a_refresh_and_numba_compiles_after(tmp_path):
    (tmp_path / "probe_kernels.py").write_text(textwrap.dedent(PROBE))
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(tmp_path), env.get("PYTHONPATH")]))

    def run() -> dict:
        done = subprocess.run(
            [sys.executable, "-c", RUN], env=env, capture_output=True, text=True, check=True
        )
        return json.loads(done.stdout.splitlines()[-1])

    compiled, loaded = run(), run()
    x = np.linspace(0.0, 3.0, 7)
    assert compiled["cache"] == loaded["cache"] == "_KernelCache"
    assert (compiled["hits"], loaded["hits"]) == (0, 1)  # compiled, then loaded
    assert compiled["linalg_before"]  # compiling refreshed numba's contexts
    assert not loaded["linalg_before"]  # loading did not
    assert loaded["value"] == compiled["value"]  # the same machine code
    assert float.fromhex(loaded["value"]) == pytest.approx(np.linalg.norm(np.sin(x)), rel=1e-14)
    assert loaded["fresh"] == pytest.approx(np.linalg.norm(np.sin(x)), rel=1e-14)
