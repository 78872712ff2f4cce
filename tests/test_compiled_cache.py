"""The compiled kernels share one cache directory, keyed on their sources."""

import os
import subprocess
import sys

import pytest

from uwsnake._compiled import cache_directory


@pytest.mark.slow  # compiles the kernels from scratch (~15 s)
def test_every_kernel_caches_in_the_package_directory(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    code = (
        "from uwsnake import FullModel, SnakeParams, LateralUndulation, simulate\n"
        "from uwsnake.control import JointPD\n"
        "from uwsnake._compiled import cache_directory\n"
        "simulate(FullModel(SnakeParams.paper()), JointPD(9, 0.01), LateralUndulation(8),"
        " duration=0.1)\n"
        "print(cache_directory())\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    directory = out.stdout.strip()
    assert directory.startswith(str(tmp_path / "uwsnake" / "numba-"))
    cached = {p.name for p in (tmp_path / "uwsnake").rglob("*.nbi")}
    # the model kernel, the compiled loop and the actuator stage are all there
    assert any("dopri_interval" in name for name in cached)
    assert any("_run_batch" in name for name in cached)
    assert any("actuator_stage" in name for name in cached)


def test_the_directory_is_keyed_on_the_compiled_sources():
    name = cache_directory().name
    assert name.startswith("numba-") and len(name) == len("numba-") + 16
