"""
4. Watch the robot swim
=======================

``uwsnake animate RUN_DIR --out robot.gif`` renders a run as a GIF or an MP4 (ffmpeg comes
with the ``imageio-ffmpeg`` dependency); ``uwsnake report RUN_DIR`` writes one HTML file
with the figures, the metrics and the animation. From Python, the same drawer:
"""

# %%
import pathlib

from uwsnake.experiments import load_scenario, run_scenario
from uwsnake.plots.animation import animate_run

result = run_scenario(load_scenario("paper-case1").with_overrides({"duration": 6.0}))
gif = animate_run(
    result, pathlib.Path("results/swim.gif"), fps=8, speed=2.0, trail=3.0, size=(400, 260)
)
print(f"{gif.name}: {gif.stat().st_size // 1024} kB")

# %%
# The view follows the robot (``view="fixed"`` shows the whole path); the grey trail is the
# last 3 s of the centre of mass, the head is red.
