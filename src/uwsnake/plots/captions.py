"""Captions of the run figures in words, with the quantities and their units.

:data:`FIGURE_CAPTIONS` holds one caption per figure name a run directory can hold
(:func:`uwsnake.plots.figures.standard_figures`, the direction and LOS figures of
:mod:`uwsnake.experiments.builders.direction`); :func:`figure_caption` gives a figure its caption
and, for a name it does not know, a caption from the name.
"""

from __future__ import annotations

from uwsnake.plots.scale import STRETCHES

__all__ = ["FIGURE_CAPTIONS", "FIGURE_TITLES", "figure_caption"]

_CLIPPED = (
    "The torque axis covers the steady band (the range the torque keeps to in most of "
    f"{STRETCHES} stretches of the run, with a margin); where the torque goes beyond it, "
    "a triangle at the edge marks each excursion and the panel's note gives the extreme "
    "values [N m]."
)

#: Short titles of the figures, by name.
FIGURE_TITLES = {
    "joint_angles": "Joint angles",
    "torques": "Joint torques",
    "trajectory": "Trajectory",
    "heading": "Heading",
    "cm_velocity": "CM velocity",
    "joint2_detail": "Joint 2 in detail",
    "ideal_deviation": "Tracking errors of the L1 controller",
    "uncertainty_matched": "Matched uncertainty: estimate and truth",
    "uncertainty_unmatched": "Unmatched uncertainty: estimate and truth",
    "cross_track_error": "Cross-track error",
}

#: Captions of the figures, by name.
FIGURE_CAPTIONS = {
    "joint_angles": (
        "Joint angles \u03c6_i [rad] against time t [s], one panel per joint (joint 1 at the "
        "tail): measured (blue), the gait reference \u03c6_ref (black, dashed) and, for an L1 "
        "run with the ideal signals, the ideal response y_id of paper eq. (12) (orange, dotted)."
    ),
    "torques": (
        "Joint torques u_i [N m] against time t [s], one panel per joint: applied (blue) and, "
        "for an L1 run with the ideal signals, the ideal torque u_id of paper eq. (12) "
        "(orange, dotted). " + _CLIPPED
    ),
    "trajectory": (
        "Path of the centre of mass (CM) in the plane, x and y [m], with the body drawn at "
        "intervals from light to dark and the head in red; an arrow gives the ocean current "
        "[m/s] where there is one."
    ),
    "heading": (
        "Heading \u03c6\u0304 = mean(\u03b8) [rad] against time t [s], with its reference "
        "[rad] (black, dashed) where the run has one and, for direction runs, its running "
        "mean over one gait period [s] (green), restarted at each step of the reference."
    ),
    "cm_velocity": (
        "Velocity of the centre of mass, x and y components [m/s], against time t [s], each "
        "with its mean over the second half of the run (red) [m/s]."
    ),
    "joint2_detail": (
        "Joint 2 in detail against time t [s] (paper Figs. 4-6): angle \u03c6_2 [rad] with the "
        "gait reference and the ideal response y_id (top), torque u_2 [N m] with the ideal "
        "torque u_id (bottom). " + _CLIPPED
    ),
    "ideal_deviation": (
        "The two tracking errors of the L1 controller per joint [rad] against time t [s]: "
        "y \u2212 y_id (blue), the deviation from the ideal response of paper eq. (12), which "
        "the L1 theory bounds; and \u03c6 \u2212 \u03c6_ref (grey), the error to the gait, "
        "which with the paper's r = gait also holds the designed lag of y_id behind the gait. "
        "The title gives the RMS of each [rad] after the transient [s]."
    ),
    "uncertainty_matched": (
        "Matched uncertainty per joint as an equivalent joint torque [N m] against time t "
        "[s]: the L1 adaptive law's estimate \u03c3\u0302_m (blue) and, where the run logs "
        "it (the paper cases), the true value \u03c3_m (orange, dotted)."
    ),
    "uncertainty_unmatched": (
        "Unmatched uncertainty [rad/s] against time t [s], one panel per component along the "
        "unmatched directions b_um: the L1 estimate \u03c3\u0302_um (blue) and, where the run "
        "logs it (the paper cases), the true value \u03c3_um (orange, dotted)."
    ),
    "cross_track_error": (
        "Cross-track error e [m], the signed distance of the CM from the path, against time "
        "t [s], with its running mean over one gait period (green)."
    ),
}


def figure_caption(name: str) -> str:
    """The caption of the figure ``name`` (a figure file's stem in a run directory).

    Parameters
    ----------
    name : str
        E.g. ``"torques"``.

    Returns
    -------
    str
        Its entry of :data:`FIGURE_CAPTIONS`; for a name not in it (a scenario's own
        figure), the name in words.
    """
    if name in FIGURE_CAPTIONS:
        return FIGURE_CAPTIONS[name]
    return f"{name.replace('_', ' ').capitalize()} (a figure of this scenario)."
