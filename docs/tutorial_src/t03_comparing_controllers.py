"""
3. Compare controllers
======================

The same case with another joint controller is one key, ``controller``: ``pd`` (the
paper's baseline), ``l1`` (the paper's), ``l1_tracking``, ``computed_torque``, ``mrac`` and
``sliding_mode`` (:doc:`../controllers`). ``uwsnake benchmark`` runs every one on eleven
harder cases (:doc:`../benchmark`); here two of them on the paper's Case 1.
"""

# %%
import numpy as np
from matplotlib.figure import Figure

from uwsnake.experiments import load_scenario, run_scenario

case1 = load_scenario("paper-case1").with_overrides({"duration": 8.0})
results = {name: run_scenario(case1.with_overrides({"controller": name})) for name in ("pd", "l1")}

# %%
# The RMS joint tracking error to the gait (all joints, after 2 s) and the RMS torque:

for name, result in results.items():
    late = result.after(2.0)
    error = result.joint_angles[late] - result.joint_references[late]
    torque = np.sqrt(np.mean(result.torques[late] ** 2))
    print(
        f"{name:3s} rms(phi - phi_ref) = {np.sqrt(np.mean(error**2)):.3f} rad, "
        f"rms torque = {torque:.3f} N m"
    )

# %%
# Joint 2 under both: the noise of Case 1 enters the joint state, which PD feeds back
# directly; the L1 controller estimates it and compensates through its low-pass filter.

figure = Figure(figsize=(7.0, 3.2), layout="constrained")
axes = figure.subplots()
for name, result in results.items():
    axes.plot(result.time, result.joint_angles[:, 1], label=name)
axes.plot(result.time, result.joint_references[:, 1], "k--", lw=1, label="gait")
axes.set(xlabel="t [s]", ylabel="phi_2 [rad]")
axes.legend(loc="upper right", fontsize="small")
