"""Figures made ahead and reused (uwsnake.plots.templates) are the figures made new."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
from uwsnake.control import JointPD
from uwsnake.plots import templates
from uwsnake.plots.figures import drawing_order, figure_jobs
from uwsnake.plots.panels import preparing_grid, take_grid
from uwsnake.plots.render import png_bytes
from uwsnake.plots.style import preparing_rows

ROBOT = dataclasses.replace(SnakeParams.paper(), n_links=4)  # 3 joints: cheap figures


@pytest.fixture(scope="module")
def run():
    """A short run (0.6 s) of a 4-link robot with synthetic L1 signals (every figure kind)."""
    result = simulate(FullModel(ROBOT), JointPD(4, 0.01), LateralUndulation(3), duration=0.6)
    rng = np.random.default_rng(3)
    shape = result.joint_angles.shape
    result.signals["y_id"] = result.joint_references * 0.9
    result.signals["u_id"] = result.torques * 1.1
    result.signals["sigma_hat_m"] = rng.normal(0.0, 0.2, shape)
    result.signals["sigma_true_m"] = rng.normal(0.1, 0.2, shape)
    result.signals["sigma_hat_um"] = rng.normal(-0.5, 0.3, shape)
    result.signals["sigma_true_um"] = rng.normal(-0.5, 0.3, shape)
    result.signals["sigma_hat_m"][3] = 40.0  # a spike beyond the steady band: marked
    return result


@pytest.fixture
def stock():
    """Keep figures in this process for the test only."""
    templates.enable()
    yield
    templates.clear()


def _draw(run, order, *, recycle: bool) -> dict[str, bytes]:
    jobs = figure_jobs(run)
    drawn = {}
    for j in order:
        for name, figure in jobs[j](run).items():
            drawn[name] = png_bytes(figure)
            if recycle:
                templates.recycle(figure)
    return drawn


def test_prepared_and_reused_figures_draw_the_bytes_of_new_ones(run, stock):
    jobs = figure_jobs(run)
    new = _draw(run, range(len(jobs)), recycle=False)
    assert len(new) == 9  # every standard figure, five of them per joint
    for steps in (
        preparing_grid(3),
        preparing_rows(1),
        preparing_rows(1, tight_x=False),
        preparing_rows(2),
    ):
        for _ in steps:
            pass
    # forwards and backwards: robust and autoscaled y-axes, clipped marks, titles alternate
    for order in (range(len(jobs)), reversed(range(len(jobs)))):
        assert _draw(run, order, recycle=True) == new
    assert templates.stock(("joint grid", 3)) == 1  # one grid served all five


def test_a_figure_is_kept_only_where_enabled(run):
    fig, panels = take_grid(3)
    assert len(panels) == 3
    assert not templates.recycle(fig)  # not enabled here: nothing kept
    for _ in preparing_grid(3):
        pass
    assert templates.stock(("joint grid", 3)) == 0


def test_drawing_order_puts_the_per_joint_figures_first(run):
    jobs = figure_jobs(run, extra=[lambda result: {}])
    order = drawing_order(jobs)
    assert sorted(order) == list(range(len(jobs)))
    names = [getattr(jobs[j], "name", None) for j in order]
    assert names[:5] == [
        "joint_angles",
        "torques",
        "ideal_deviation",
        "uncertainty_matched",
        "uncertainty_unmatched",
    ]
    assert names[-1] is None  # a scenario's own figure last


def test_repeating_ticks_are_matplotlibs_and_follow_the_view():
    from matplotlib.figure import Figure
    from matplotlib.ticker import AutoLocator, ScalarFormatter

    from uwsnake.plots.ticking import RepeatingFormatter, RepeatingLocator

    fig = Figure(figsize=(4, 3))
    ours, theirs = fig.subplots(1, 2)
    ours.xaxis.set_major_locator(RepeatingLocator())
    ours.xaxis.set_major_formatter(RepeatingFormatter())
    theirs.xaxis.set_major_locator(AutoLocator())
    theirs.xaxis.set_major_formatter(ScalarFormatter())
    for low, high in [(0.0, 20.0), (0.0, 20.0), (-3e-4, 7e-4), (1000.0, 1000.5), (0.0, 20.0)]:
        for ax in (ours, theirs):
            ax.set_xlim(low, high)
        locs = ours.xaxis.get_majorticklocs()
        assert np.array_equal(locs, theirs.xaxis.get_majorticklocs())
        assert ours.xaxis.major.formatter.format_ticks(locs) == (
            theirs.xaxis.major.formatter.format_ticks(locs)
        )
        assert ours.xaxis.major.formatter.get_offset() == theirs.xaxis.major.formatter.get_offset()
