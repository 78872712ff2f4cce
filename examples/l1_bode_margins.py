"""
Bode plots and margins of the L1 joint design
=============================================

Bode plots and stability margins of the L1 joint design with python-control.

Builds the paper's design (simplified model at v_ref = 0.2 m/s, decoupled state feedback,
C1 = C2 = 75/((s + 5)(s + 15)), T = 0.01 s), takes its pieces as python-control objects,
closes the sampled MIMO loop by signal name, and breaks it at joint 4's actuator (the other
joints closed) to read its margins with uwsnake.control.l1_margins and plot its frequency
response with python-control (docs/l1-margins.md says why the margins are not read with
python-control's own ``margin``/``stability_margins`` on this 64-state loop).
"""

import control
import numpy as np
from matplotlib.figure import Figure

from uwsnake import SimplifiedModel, SnakeParams
from uwsnake.control.joint_l1 import JointL1Controller
from uwsnake.control.l1_margins import joint_loop, joint_margins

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
# the loop broken at joint 4's actuator, the other joints closed: a discrete python-control
# StateSpace from the torque applied there to minus the torque commanded (1 / (1 + L))
joint = 4
loop = joint_loop(controller, joint=joint)
margins = joint_margins(controller, joints=[joint])[joint]
print(
    f"joint {joint} loop (other joints closed): stable for an actuator gain in "
    f"({margins.gain_lower:.3f}, {margins.gain_upper:.1f}), phase margin "
    f"{margins.phase_margin:.1f} deg at {margins.crossover:.1f} rad/s, delay margin "
    f"{1e3 * margins.delay_margin:.0f} ms"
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
