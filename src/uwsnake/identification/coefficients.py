"""The fluid coefficients the identification fits: the one list, with units and roles.

Every module of :mod:`uwsnake.identification` takes the names from here (the fit's unknowns,
the report's units, the synthetic perturbations, the plan). They are fields of
:class:`~uwsnake.params.SnakeParams` (docs/model.md).
"""

from __future__ import annotations

from uwsnake.params import coefficient, coefficient_names

__all__ = ["COEFFICIENTS", "CURRENT_NAMES", "TANGENTIAL", "UNITS"]

#: The order of the unknowns and the report's rows since 0.1.0 (linear drag and the added mass
#: first); a coefficient that joins the table later comes after these.
_FIT_ORDER = ("c_t", "c_n", "mu_n", "c_t2", "c_n2", "lambda1", "lambda2", "lambda3")
#: The coefficients the fit can estimate: those :data:`uwsnake.params.COEFFICIENTS` marks
#: identifiable, in the fit's order.
COEFFICIENTS = tuple(
    sorted(
        coefficient_names(identifiable=True),
        key=lambda name: _FIT_ORDER.index(name) if name in _FIT_ORDER else len(_FIT_ORDER),
    )
)
#: Names of the current's two components.
CURRENT_NAMES = ("V_x", "V_y")
#: Units of every fitted quantity (the coefficients' from the table).
UNITS = {name: coefficient(name).unit for name in COEFFICIENTS} | dict.fromkeys(
    CURRENT_NAMES, "m/s"
)
#: The linear and quadratic tangential drag: one speed determines only their sum.
TANGENTIAL = coefficient_names(family="drag", normal_drag=False)
