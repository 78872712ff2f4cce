"""
Your own joint controller, checked and compared with PD
=======================================================

Write your own joint controller, check it against the contract, and compare it with PD.

The controller below adds the torque the simplified model (paper eq. (1)) needs to follow the
gait, J1 (ddphi_ref + mu dphi_ref + M_v1 phi_ref), to a PD feedback (a model-based
improvement over PD).
"""

import numpy as np
from matplotlib.figure import Figure

from uwsnake import FullModel, LateralUndulation, SnakeParams, simulate
from uwsnake.control import Controller, JointPD, check_controller
from uwsnake.models import chain_matrices
from uwsnake.models.simplified import SimplifiedModel


class FeedforwardPD(Controller):
    """PD plus the feedforward of paper eq. (1) (uses only the measured joint state)."""

    def __init__(self, design: SimplifiedModel, sample_time: float, kp=1.5, kd=0.05):
        self.sample_time = sample_time
        self.kp, self.kd = kp, kd
        self.inertia = np.array(design.J1)
        self.damping, self.stiffness = design.mu, np.array(design.Mv1)
        self.n = design.n
        self.d = chain_matrices(self.n).D

    def reset(self, t0, x0, reference):
        pass  # no internal state

    def update(self, t, x, reference):
        phi, dphi = self.d @ x[: self.n], self.d @ x[self.n + 2 : 2 * self.n + 2]
        feedback = self.kp * (reference.joint_angles - phi) + self.kd * (
            reference.joint_rates - dphi
        )
        demand = (
            reference.joint_accelerations
            + self.damping * reference.joint_rates
            + self.stiffness @ reference.joint_angles
        )
        return feedback + self.inertia @ demand  # eq. (1) solved for u


params = SnakeParams.paper()
model = FullModel(params)
gait = LateralUndulation(8, amplitude=np.pi / 10, frequency=np.pi, phase_shift=np.pi / 4)
mine = FeedforwardPD(SimplifiedModel(params), 0.01)
check_controller(mine, params.n_links, reference=gait(0.0))  # raises if a rule is broken

figure = Figure(figsize=(7.0, 3.0), layout="constrained")
axes = figure.subplots()
for name, controller in (("PD", JointPD(9, 0.01)), ("PD + feedforward", mine)):
    result = simulate(model, controller, gait, duration=20.0)
    late = result.after(5.0)
    error = result.joint_angles[late] - result.joint_references[late]
    print(f"{name:18s} RMS tracking error {np.sqrt(np.mean(error**2)):.4f} rad")
    axes.plot(result.time, result.joint_angles[:, 3] - result.joint_references[:, 3], label=name)
axes.set(xlabel="t [s]", ylabel="phi_4 - phi_ref,4 [rad]", xlim=(15, 20))
axes.legend(loc="upper right", fontsize="small")
