"""Draw the README's pictures: the robot swimming (GIF) and its joint tracking (PNG).

Both come from one run of the paper's Case 1 (``paper-case1``: the L1 joint controller on the
full model, white noise on the joint state, 20 s, seed 0):

- ``docs/_static/swimming.gif``: the robot swimming, 8 s of the run at twice real time;
- ``docs/_static/tracking.png``: joint 2's angle y with the ideal y_id of paper eq. (12) and
  the gait, and its torque: the paper's Fig. 3-4 claim that y lies on y_id after the
  transient (docs/paper-reproduction.md).

Run from the repository root, ``python docs/readme_figures.py`` (about a minute); the files are
small and committed. ``tests/test_readme.py`` checks that the README shows them.
"""

from __future__ import annotations

import pathlib

import numpy as np

from uwsnake.experiments import load_scenario, run_scenario
from uwsnake.plots.animation import animate_run
from uwsnake.plots.figures import plot_joint_detail
from uwsnake.sim.result import Result

STATIC = pathlib.Path(__file__).resolve().parent / "_static"
GIF_SECONDS = 8.0  # of the run, from t = 4 s (after the transient)


def tracking_figure(result: Result, path: pathlib.Path) -> pathlib.Path:
    """Joint 2 over the run's first 10 s: y, y_id and the gait; the torque and u_id."""
    window = result.window(0, int(np.searchsorted(result.time, 10.0)) + 1)
    figure = plot_joint_detail(window, joint=2)
    figure.set_size_inches(7.0, 4.2)
    figure.savefig(path, dpi=90)
    return path


def swimming_gif(result: Result, path: pathlib.Path) -> pathlib.Path:
    """The robot from t = 4 s, 2x real time, 8 frames per second, 360 x 240 pixels."""
    start = int(np.searchsorted(result.time, 4.0))
    stop = int(np.searchsorted(result.time, 4.0 + GIF_SECONDS)) + 1
    return animate_run(
        result.window(start, stop), path, fps=8, speed=2.0, trail=3.0, size=(360, 240)
    )


def main() -> None:
    """Run paper-case1 and write both pictures into docs/_static/."""
    STATIC.mkdir(exist_ok=True)
    result = run_scenario(load_scenario("paper-case1"))
    for path in (
        tracking_figure(result, STATIC / "tracking.png"),
        swimming_gif(result, STATIC / "swimming.gif"),
    ):
        print(f"wrote {path.relative_to(STATIC.parent.parent)} ({path.stat().st_size // 1024} kB)")


if __name__ == "__main__":
    main()
