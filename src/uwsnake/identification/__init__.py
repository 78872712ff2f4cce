"""Identification of the fluid coefficients from logged runs (docs/identification.md).

Fit c_t, c_n, mu_n, c_t2, c_n2, lambda1, lambda2, lambda3 (and optionally a constant current)
by simulation error: the logged torques are replayed open loop over windows (multiple
shooting, every window's starting state fitted too) and a Levenberg-Marquardt fit with the
window starts eliminated (condensing) matches the replayed joint angles, joint rates,
heading and CM position to the logged ones; the Jacobian at the optimum gives the
confidence intervals and the identifiability report. One robot, one or more logs, of any
kind (:func:`read_log`): uwsnake's run directories (:func:`load_log`), CSV logs of any
logger (:func:`load_csv_log`, columns and units from :func:`parse_columns`), ROS 2 logs,
MCAP files or rosbag2 directories (:func:`load_ros_log`, the optional extra ``ros``).
:func:`plan_experiment` proposes the runs to log (D-optimal).
"""

from uwsnake.identification.coefficients import COEFFICIENTS
from uwsnake.identification.data import (
    LogError,
    MeasuredLog,
    NoiseLevels,
    checked_log,
    load_log,
    log_from_result,
)
from uwsnake.identification.fit import Direction, Estimate, Identification, LogFit, identify
from uwsnake.identification.plan import Candidate, Plan, plan_experiment
from uwsnake.identification.problem import FitProblem
from uwsnake.identification.replay import ReplayTorques
from uwsnake.identification.rosbag import is_ros_log
from uwsnake.identification.roslog import load_ros_log
from uwsnake.identification.sources import read_log
from uwsnake.identification.tables import ColumnMap, load_csv_log, parse_columns

__all__ = [
    "COEFFICIENTS",
    "Candidate",
    "ColumnMap",
    "Direction",
    "Estimate",
    "FitProblem",
    "Identification",
    "LogError",
    "LogFit",
    "MeasuredLog",
    "NoiseLevels",
    "Plan",
    "ReplayTorques",
    "checked_log",
    "identify",
    "is_ros_log",
    "load_csv_log",
    "load_log",
    "load_ros_log",
    "log_from_result",
    "parse_columns",
    "plan_experiment",
    "read_log",
]
