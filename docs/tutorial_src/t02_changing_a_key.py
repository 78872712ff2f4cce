"""
2. Change a key: track the gait itself
======================================

Every setting of a scenario is a *key* with a type, a unit, a default and a range
(``uwsnake show paper-case1 --keys`` lists them; :doc:`../scenarios` is the table). With the
paper's choice ``l1.reference = "gait"`` the L1 controller's reference is the gait, and the
joints follow the ideal response ``y_id``, which lags the gait. ``l1.reference = "inverse"``
shapes the reference through the inverse of the reference system, so that the joints follow
the gait itself.
"""

# %%
# The same key from Python: a scenario is loaded, changed with ``with_overrides`` (checked
# against the key table: a wrong name or value is an error naming it) and run.

import numpy as np
from matplotlib.figure import Figure

from uwsnake.experiments import load_scenario, run_scenario

paper = load_scenario("paper-case3").with_overrides({"duration": 8.0})
runs = {
    '"gait" (the paper)': run_scenario(paper),
    '"inverse"': run_scenario(paper.with_overrides({"l1.reference": "inverse"})),
}

# %%
# Joint 4 against the gait, and the RMS tracking error to the gait after 2 s:

figure = Figure(figsize=(7.0, 3.2), layout="constrained")
axes = figure.subplots()
for label, result in runs.items():
    late = result.after(2.0)
    error = result.joint_angles[late] - result.joint_references[late]
    print(f"l1.reference = {label:20s} rms(phi - phi_ref) = {np.sqrt(np.mean(error**2)):.4f} rad")
    axes.plot(result.time, result.joint_angles[:, 3], label=f"l1.reference = {label}")
reference = runs['"inverse"']
axes.plot(reference.time, reference.joint_references[:, 3], "k--", lw=1, label="gait")
axes.set(xlabel="t [s]", ylabel="phi_4 [rad]", xlim=(4, 8))
axes.legend(loc="upper right", fontsize="small")

# %%
# On the command line the same change is
# ``uwsnake run paper-case3 --set l1.reference='inverse' --out results/inverse``.
