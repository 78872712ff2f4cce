"""
5. Your robot: identify its fluid coefficients from a log
=========================================================

The controller is designed from a model; your robot's drag and added mass are not the
paper's. ``uwsnake identify LOG`` fits them to a logged run (a uwsnake run directory, an
MCAP file or a ROS 2 bag, :doc:`../identification`) by simulation error, with 95 %
confidence intervals and a report of what the log cannot tell apart.

Here the "robot" is simulated: the paper's robot with every coefficient 30 % off, excited
by a schedule of gaits under joint PD for 10 s, logged with sensor noise. The fit starts
from the paper's coefficients.
"""

# %%
from uwsnake import SnakeParams
from uwsnake.identification import identify, log_from_result
from uwsnake.identification.report import fit_figure
from uwsnake.identification.synthetic import noisy_log, perturbed, synthetic_run

paper = SnakeParams.paper()
factors = dict(
    c_t=1.3, c_n=0.7, mu_n=1.3, c_t2=0.7, c_n2=1.3, lambda1=0.7, lambda2=1.3, lambda3=0.7
)
robot = perturbed(paper, factors)
log = log_from_result(
    noisy_log(synthetic_run(robot, duration=10.0), seed=1, recorded=paper), "log"
)
fit = identify(log)

# %%
# The estimates against the truth (which a real log does not give you):

for estimate in fit.estimates:
    true = getattr(robot, estimate.name)
    print(
        f"{estimate.name:8s} true {true:.4g}  fitted {estimate.value:.4g}  "
        f"95 % [{estimate.interval[0]:.4g}, {estimate.interval[1]:.4g}]  "
        f"{'identifiable' if estimate.identifiable else 'not identifiable'}"
    )

# %%
# The logged joint angles against the replay with the fitted coefficients:

figure = fit_figure(fit)

# %%
# ``uwsnake identify`` writes the same numbers to ``identified.json`` and a scenario TOML
# with the fitted ``robot.*`` keys, so the next design uses your robot's model.
