"""
The paper's Case 1: the output y against the ideal y_id
=======================================================

Run the paper's Case 1 (Figs. 3-4) programmatically and compare y with the ideal y_id.
"""

import numpy as np

from uwsnake.experiments import load_scenario, run_scenario
from uwsnake.plots.figures import plot_joint_detail, save_figure

scenario = load_scenario("paper-case1").with_overrides({"duration": 10.0})
result = run_scenario(scenario)  # full model + Case 1 noise; logs y_id, u_id (eq. (12))

late = result.after(2.0)
gap = result.joint_angles[late] - result.signals["y_id"][late]
print(f"rms(y - y_id) = {np.sqrt(np.mean(gap**2)):.4f} rad, max = {np.abs(gap).max():.4f} rad")
figure = plot_joint_detail(result, joint=2)  # y (blue) on y_id (dotted), and the torque
save_figure(figure, "paper_case1_joint2.png")
print("wrote paper_case1_joint2.png")
