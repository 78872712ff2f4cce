"""The fluid coefficients the identification fits: the one list, with units and roles.

Every module of :mod:`uwsnake.identification` takes the names from here (the fit's unknowns,
the report's units, the synthetic perturbations, the plan). They are fields of
:class:`~uwsnake.params.SnakeParams` (docs/model.md).
"""

from __future__ import annotations

__all__ = ["COEFFICIENTS", "CURRENT_NAMES", "TANGENTIAL", "UNITS"]

#: The coefficients the fit can estimate, in the order of the unknowns and the report.
COEFFICIENTS = ("c_t", "c_n", "mu_n", "c_t2", "c_n2", "lambda1", "lambda2", "lambda3")
#: Names of the current's two components.
CURRENT_NAMES = ("V_x", "V_y")
#: Units of every fitted quantity.
UNITS = {
    "c_t": "N s/m",
    "c_n": "N s/m",
    "mu_n": "kg",
    "c_t2": "N s^2/m^2",
    "c_n2": "N s^2/m^2",
    "lambda1": "kg m^2",
    "lambda2": "N m s",
    "lambda3": "N m s^2",
    "V_x": "m/s",
    "V_y": "m/s",
}
#: The linear and quadratic tangential drag: one speed determines only their sum.
TANGENTIAL = ("c_t", "c_t2")
