"""
1. Install, run the paper's Case 1, read its figures
=====================================================

uwsnake needs Python >= 3.11. From a clone of the repository::

    make demo          # creates .venv, installs uwsnake, runs paper-case1 -> results/paper-case1/
    source .venv/bin/activate

or, in an environment of your own, ``pip install -e .`` (``pip install -e ".[rl]"`` adds the
Gymnasium environment). The command line and Python do the same things; this page uses the
command line from Python so that the commands are the ones you type.
"""

# %%
# The first run
# -------------
# ``uwsnake run`` takes a scenario (a built-in name or a TOML file) and writes a results
# directory. Here 10 s of the paper's Case 1 (the full model, white noise on the joint
# state, the L1 joint controller): it prints the metrics of the run, each with its unit and
# meaning.

import json
import pathlib

from uwsnake.cli import main

status = main(["run", "paper-case1", "--set", "duration=10", "--out", "results/first"])
assert status == 0  # the exit status of the command (2: bad input, 3: divergence)

# %%
# What the directory holds
# ------------------------
# ``timeseries.csv`` (one row per sample), ``summary.json`` (the metrics), ``scenario.toml``
# (every key as run: running it again gives the same numbers), the figures and a
# ``manifest.json`` with the size and SHA-256 of each file (:doc:`../results`).

run = pathlib.Path("results/first")
print(sorted(path.name for path in run.iterdir()))
summary = json.loads((run / "summary.json").read_text())
print(f"rms(y - y_id) = {summary['metrics']['rms_y_minus_y_id']:.4f} rad")

# %%
# Reading the figures
# -------------------
# ``joint_angles.png``: one panel per joint, joint 1 at the tail. The blue line is the
# measured angle, the dashed black line the gait reference and the dotted orange line the
# ideal response ``y_id`` of the paper's eq. (12), what the L1 controller would give if its
# uncertainty estimate were exact. After a transient of about a second the blue line lies on
# the orange one: this is the paper's claim for Figs. 3-4. The gait itself is followed with a
# lag, by design (with ``r`` = the gait, ``y_id`` lags the gait by 34 degrees).

joint_angles = run / "joint_angles.png"

# %%
# ``joint2_detail.png``: joint 2 alone, angle on top and torque below. The torque jitters
# with the white noise of Case 1; the ideal torque ``u_id`` (dotted) cancels the noise at
# once, which the filtered L1 torque cannot, and the angle still stays on ``y_id`` because
# the robot's own dynamics filter the residual.

joint2 = run / "joint2_detail.png"

# %%
# ``trajectory.png``: the path of the centre of mass with the body drawn at intervals (light
# to dark, head in red). Lateral undulation swims the robot forward along x.

trajectory = run / "trajectory.png"

# %%
# ``ideal_deviation.png``: the two tracking errors per joint, ``y - y_id`` (what the L1
# theory bounds) and ``phi - phi_ref`` (the error to the gait). Their RMS after the transient
# is in the title.

ideal_deviation = run / "ideal_deviation.png"
