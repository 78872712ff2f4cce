"""The cost of swimming: mean power, energy per metre and the cost of transport of a run."""

from __future__ import annotations

import math

__all__ = ["STANDARD_GRAVITY", "transport_metrics"]

#: Standard gravity [m/s^2] (the conventional value, CGPM 1901).
STANDARD_GRAVITY = 9.80665


def transport_metrics(energy: float, distance: float, *, duration: float, mass: float) -> dict:
    """What swimming a distance costs, from the actuators' work over the whole run.

    Parameters
    ----------
    energy : float
        Actuator work over the run [J] (``energy`` of
        :func:`uwsnake.analysis.metrics.tracking_metrics`).
    distance : float
        Length of the CM path over the same run [m] (``distance_travelled`` of
        :func:`uwsnake.analysis.metrics.locomotion_metrics`).
    duration : float
        Keyword-only. The run's length [s].
    mass : float
        Keyword-only. The robot's total mass [kg].

    Returns
    -------
    dict
        ``mean_power`` [W] (``energy / duration``), ``energy_per_metre`` [J/m] (``energy /
        distance``) and ``cost_of_transport`` [-] (``energy / (m g distance)``, the
        dimensionless cost of transport of Tucker 1975, *Am. Sci.* 63, 413-419); NaN where
        the divisor is not positive.
    """

    def ratio(numerator: float, divisor: float) -> float:
        return numerator / divisor if divisor > 0 and math.isfinite(divisor) else math.nan

    return {
        "mean_power": ratio(energy, duration),
        "energy_per_metre": ratio(energy, distance),
        "cost_of_transport": ratio(energy, mass * STANDARD_GRAVITY * distance),
    }
