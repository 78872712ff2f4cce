"""Figures drawn to PNG bytes in this and forked processes (uwsnake.plots.render)."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.figure import Figure

from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
from uwsnake.control import JointPD
from uwsnake.io.rundir import write_run
from uwsnake.plots.figures import standard_figures
from uwsnake.plots.render import FigureRenderer, _figures_input, png_bytes, render_figures
from uwsnake.plots.robot import robot_pose
from uwsnake.plots.sampling import body_indices
from uwsnake.plots.trajectory import plot_trajectory

ROBOT = dataclasses.replace(SnakeParams.paper(), n_links=3)  # 2 joints: cheap figures
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
pytestmark = pytest.mark.slow  # each test draws the standard figures (a few seconds)


@pytest.fixture(scope="module")
def run():
    """A short run (0.5 s) of a 3-link robot with synthetic ideal signals."""
    result = simulate(FullModel(ROBOT), JointPD(3, 0.01), LateralUndulation(2), duration=0.5)
    result.signals["y_id"] = result.joint_references * 0.9
    return result


def _children() -> set[int]:
    """This process's child processes (Linux: /proc), whoever started them."""
    tasks = f"/proc/{os.getpid()}/task"
    if not os.path.isdir(tasks):
        pytest.skip("no /proc to list child processes")
    return {
        int(pid)
        for task in os.listdir(tasks)
        for pid in open(f"{tasks}/{task}/children").read().split()
    }


def _panel(title: str):
    def make(result) -> dict[str, Figure]:
        fig = Figure(figsize=(3, 2))
        fig.subplots().plot(result.time, result.heading)
        fig.suptitle(title)
        return {title: fig}

    return make


def test_forked_figures_are_the_figures_drawn_here(run, tmp_path):
    extra = [_panel("extra_a"), _panel("extra_b")]
    here = render_figures(run, extra=extra, workers=1)
    forked = render_figures(run, extra=extra, workers=2)
    assert list(forked) == list(here) == [*standard_figures(run, extra=extra)]
    assert forked == here  # the same bytes whichever process drew them
    assert all(png.startswith(PNG_SIGNATURE) for png in here.values())
    assert here["extra_a"] == png_bytes(_panel("extra_a")(run)["extra_a"])
    write_run(run, tmp_path / "out", figures=forked)  # PNG bytes are written as they are
    for name, png in forked.items():
        assert (tmp_path / "out" / f"{name}.png").read_bytes() == png


def test_figures_rendered_later_are_written_after_the_data_files(run, tmp_path):
    here = render_figures(run, workers=1)
    with FigureRenderer(processes=2) as renderer:  # draws while the data files are written
        write_run(run, tmp_path / "out", figures=renderer.render_later(run))
    for name, png in here.items():
        assert (tmp_path / "out" / f"{name}.png").read_bytes() == png
    with FigureRenderer(processes=0) as renderer:  # no processes: drawn at once, here
        assert renderer.render_later(run)() == here


def test_an_extra_figure_replaces_the_standard_one_of_its_name(run):
    figures = render_figures(run, extra=[_panel("heading")], workers=2)
    assert figures["heading"] == png_bytes(_panel("heading")(run)["heading"])


def test_an_error_in_a_forked_process_is_raised_with_its_traceback(run):
    def broken(result):
        raise ArithmeticError("broken figure maker")

    before = _children()  # other tests' processes (a resource tracker, a pool) may remain
    with pytest.raises(RuntimeError, match=r"ArithmeticError: broken figure maker(.|\n)*Trace"):
        render_figures(run, extra=[broken], workers=2)
    assert _children() <= before  # every process it forked reaped


def test_leaving_the_block_ends_the_processes_that_did_not_draw():
    before = _children()
    with pytest.raises(KeyboardInterrupt), FigureRenderer(processes=2):
        assert len(_children() - before) == 1  # the renderer, forked at the start
        raise KeyboardInterrupt  # e.g. Ctrl-C during the simulation
    assert _children() <= before


def test_figures_handed_over_but_never_collected_end_with_the_block(run):
    before = _children()
    with pytest.raises(OSError), FigureRenderer(processes=2) as renderer:
        renderer.render_later(run)
        raise OSError("disk full")  # e.g. writing the data files failed
    assert _children() <= before  # the process drawing them ended and reaped


def test_workers_is_checked(run):
    with pytest.raises(ValueError, match="workers"):
        render_figures(run, workers=0)
    with pytest.raises(ValueError, match="processes"):
        FigureRenderer(processes=-1)


def _extra_a(result) -> dict[str, Figure]:
    """A scenario's own figure maker that pickles (a module-level function)."""
    return _panel("extra_a")(result)


def test_a_renderer_told_the_robot_ahead_draws_the_same_bytes(run):
    here = render_figures(run, extra=[_extra_a], workers=1)
    before = _children()
    with FigureRenderer(processes=2) as renderer:  # made before the run, as uwsnake run does
        (forked,) = _children() - before
        renderer.prepare(joints=run.n_links - 1, extra=[_extra_a])  # sent to it
        assert _children() - before == {forked}
        assert renderer.render(run) == here
    with FigureRenderer(processes=2) as renderer:
        (forked,) = _children() - before
        renderer.prepare(joints=run.n_links - 1, extra=[lambda result: _extra_a(result)])
        (again,) = _children() - before  # a lambda does not pickle: a new renderer has it
        assert again != forked
        assert renderer.render(run) == here
    assert _children() <= before
    with pytest.raises(ValueError, match="joints"), FigureRenderer(processes=0) as renderer:
        renderer.prepare(joints=0)


#: Made in a new interpreter: a renderer forked first (as ``uwsnake run`` does), a run made
#: after; its probe figure fails in a figure process that holds the model's kernels.
_NO_MODEL_SCRIPT = """
import dataclasses, sys
from uwsnake.plots.render import FigureRenderer
HEAVY = ("numba", "llvmlite", "scipy", "uwsnake.models.full", "uwsnake._compiled")
def probe(result):
    if heavy := [name for name in HEAVY if name in sys.modules]:
        raise RuntimeError(f"the figure process imported {heavy}")
    return {}
with FigureRenderer(extra=[probe], processes=2) as renderer:
    from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
    from uwsnake.control import JointPD
    robot = dataclasses.replace(SnakeParams.paper(), n_links=3)
    run = simulate(FullModel(robot), JointPD(3, 0.01), LateralUndulation(2), duration=0.2)
    assert "numba" in sys.modules  # this process has the model
    renderer.prepare(joints=2)
    print(sorted(renderer.render(run)))
"""


def test_the_figure_processes_never_import_the_model():
    environment = {**os.environ, "MPLBACKEND": "Agg"}
    done = subprocess.run(
        [sys.executable, "-c", _NO_MODEL_SCRIPT], capture_output=True, text=True, env=environment
    )
    assert done.returncode == 0, done.stderr
    assert "trajectory" in done.stdout


def test_the_bodies_sent_are_those_the_trajectory_figure_computes(run):
    decimated, step, bodies = _figures_input(run)
    assert decimated is run and step == 1
    old_indices = np.unique(np.rint(np.linspace(0, run.time.size - 1, 6)).astype(int))
    assert np.array_equal(body_indices(run.time), old_indices)
    model_bodies = robot_pose(FullModel(ROBOT), run.states[old_indices]).body
    assert bodies.tobytes() == model_bodies.tobytes()  # bit for bit
    assert png_bytes(plot_trajectory(run, bodies=bodies)) == png_bytes(plot_trajectory(run))
    with pytest.raises(ValueError, match=r"bodies has shape \(5, 4, 2\)"):
        plot_trajectory(run, bodies=bodies[1:])
