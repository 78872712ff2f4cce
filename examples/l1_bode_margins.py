"""Bode plots and stability margins of the L1 joint design with python-control.

Builds the paper's design (simplified model at v_ref = 0.2 m/s, decoupled state feedback,
C1 = C2 = 75/((s + 5)(s + 15)), T = 0.01 s), takes its pieces as python-control objects and
breaks the sampled loop at the input of joint 4 to read gain and phase margins.
"""

import control
import numpy as np
from matplotlib.figure import Figure

from uwsnake import SimplifiedModel, SnakeParams
from uwsnake.control.joint_l1 import JointL1Controller

design = SimplifiedModel(SnakeParams.paper(), v_ref=0.2)
controller = JointL1Controller(design, sample_time=0.01)

plant = design.state_space()  # dx = A_p x + b u, outputs phi and dphi (signals phi[i], dphi[i])
reference = controller.feedback.closed_loop()  # A_m = A_p - b K
c1 = controller.l1.C1.as_transfer_function()  # the paper's C(s)
unmatched = controller.l1.filter_unmatched  # C2 H_m^-1 H_um (8 x 8)
l1 = controller.as_state_space()  # [phi; dphi; phi_ref] -> u_bar = -K x + u_L1, dt = T

# the plant seen by the controller: sampled with a zero-order hold
sampled = control.c2d(plant, controller.sample_time, method="zoh")
# the whole sampled MIMO loop, connected by signal name (u, phi, dphi); its poles must lie
# inside the unit circle
closed = control.interconnect([sampled, l1], inputs="phi_ref", outputs="phi")
radius = np.max(np.abs(control.poles(closed)))
print(
    f"sampled closed loop (plant + L1 + state feedback): max |pole| = {radius:.4f} (< 1: stable)"
)
print(f"static gain phi_ref -> phi: identity to {np.abs(closed.dcgain() - np.eye(8)).max():.1e}")
# loop broken at joint 4's input (phi_ref = 0, the other joints' inputs held at zero):
# u4 -> sampled plant -> joint state -> controller -> u4, with the negative feedback sign
feedback_part = l1[:, : 2 * design.n_joints]  # the inputs phi[i], dphi[i]
joint = 3
loop = -(feedback_part * sampled)[joint, joint]

# A_p is open-loop unstable (Re up to +0.56 1/s), so read the SISO margins with the Nyquist
# criterion in mind: a gain margin below 0 dB here means the loop tolerates a gain *reduction*
# only down to that factor.
gain_margin, phase_margin, _, crossover = control.margin(loop)
print(
    f"joint {joint + 1} loop (other joints' inputs at zero): gain margin "
    f"{20 * np.log10(gain_margin):.1f} dB, phase margin {phase_margin:.1f} deg "
    f"at {crossover:.1f} rad/s"
)
print(f"reference system poles: {np.unique(np.round(control.poles(reference), 6))}")
print(
    f"C2 H_m^-1 H_um: {unmatched.nstates} states, all poles stable: "
    f"{bool(np.all(np.real(control.poles(unmatched)) < 0))}"
)

omega = np.logspace(-1, np.log10(0.99 * np.pi / controller.sample_time), 400)
fig = Figure(figsize=(7, 6), layout="constrained")
mag_ax, phase_ax = fig.subplots(2, 1, sharex=True)
ideal = reference * controller.l1.K_g  # y_id = H_m K_g r (unit static gain)
for system, label in ((c1, "C(s)"), (ideal[0, 0], "H_m K_g, joint 1"), (loop, "loop at joint 4")):
    response = control.frequency_response(system, omega)
    mag_ax.semilogx(omega, 20 * np.log10(np.abs(response.complex)), label=label)
    phase_ax.semilogx(omega, np.degrees(np.unwrap(np.angle(response.complex))), label=label)
mag_ax.set_ylabel("magnitude [dB]")
phase_ax.set_ylabel("phase [deg]")
phase_ax.set_xlabel("frequency [rad/s]")
mag_ax.legend()
mag_ax.grid(True, which="both", alpha=0.3)
phase_ax.grid(True, which="both", alpha=0.3)
fig.savefig("l1_bode.png", dpi=110)
print("wrote l1_bode.png")
