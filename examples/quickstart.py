"""
Quick start: the paper's robot swimming under joint PD
======================================================

Simulate the paper's robot swimming with lateral undulation under joint PD control.
"""

import numpy as np

from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
from uwsnake.control import JointPD
from uwsnake.plots.trajectory import plot_trajectory

params = SnakeParams.paper()  # 9 links of 0.125 m, the paper's Sec. 4 coefficients
model = FullModel(params)
gait = LateralUndulation(
    params.n_links - 1, amplitude=np.pi / 8, frequency=0.3 * np.pi, phase_shift=np.pi / 4
)
result = simulate(model, JointPD(params.n_links, sample_time=0.01), gait, duration=60.0)

late = result.after(30.0)
error = result.joint_angles[late] - result.joint_references[late]
print(f"RMS joint tracking error: {np.sqrt(np.mean(error**2)):.4f} rad")
print(f"mean forward speed over the last 30 s: {result.cm_velocity[late, 0].mean():.3f} m/s")
print(f"final CM position: {result.cm_position[-1]} m, heading {result.heading[-1]:.3f} rad")

# %%
# The path of the centre of mass, with the body drawn at intervals (head in red):
figure = plot_trajectory(result)
