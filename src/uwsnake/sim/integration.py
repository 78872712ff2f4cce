"""How the plant is integrated between samples: one settings object for every executor.

:class:`Integration` holds the integrator, its steps or tolerances and the divergence bound,
with their defaults named once here. :class:`~uwsnake.sim.Simulation`,
:func:`~uwsnake.sim.simulate` and the scenario's ``simulation`` table all pass one; the
Python executor reads it, and the planner hands its fields to the compiled loop.
"""

from __future__ import annotations

from dataclasses import dataclass

from uwsnake.validation import check_integer, check_real, check_tolerance

__all__ = [
    "ADAPTIVE_ATOL",
    "ADAPTIVE_RTOL",
    "DEFAULT_MAX_RATE",
    "INTEGRATORS",
    "SOLVE_IVP_ATOL",
    "SOLVE_IVP_RTOL",
    "Integration",
]

#: Plant integrators: Dormand-Prince 5(4) with error control in every sample interval (the
#: default), fixed-step classical RK4 (both compiled), or scipy's DOP853 for verification.
INTEGRATORS = ("adaptive", "rk4", "solve_ivp")
#: Default local error tolerances of the ``"adaptive"`` integrator (docs/performance.md).
ADAPTIVE_RTOL, ADAPTIVE_ATOL = 1e-8, 1e-10
#: Default local error tolerances of ``"solve_ivp"`` (a reference: tighter than adaptive).
SOLVE_IVP_RTOL, SOLVE_IVP_ATOL = 1e-10, 1e-12
#: Default divergence bound on every link rate [rad/s] and CM speed component [m/s].
DEFAULT_MAX_RATE = 1e3


@dataclass(frozen=True, kw_only=True)
class Integration:
    """How the plant is integrated over each sample period, validated on construction.

    Parameters
    ----------
    integrator : {"adaptive", "rk4", "solve_ivp"}
        ``"adaptive"`` (default): compiled Dormand-Prince 5(4) steps controlled to ``rtol``,
        ``atol`` inside each sample interval (the inputs are held, so the steps restart at
        every sample); ``"rk4"``: compiled fixed-step RK4 with ``substeps`` steps per period;
        ``"solve_ivp"``: scipy's DOP853 with ``rtol``, ``atol`` restarted every period (for
        verification).
    substeps : int
        RK4 steps per period (>= 1; ``"rk4"`` only); the step divides T exactly.
    rtol, atol : float, optional
        Local error tolerances of ``"adaptive"`` (default :data:`ADAPTIVE_RTOL`,
        :data:`ADAPTIVE_ATOL`) and ``"solve_ivp"`` (default :data:`SOLVE_IVP_RTOL`,
        :data:`SOLVE_IVP_ATOL`); ``None`` takes the default, which the object then holds.
    max_rate : float
        Divergence bound on every link rate [rad/s] and CM speed component [m/s] (default
        :data:`DEFAULT_MAX_RATE`).

    Raises
    ------
    ValueError
        For an unknown integrator, ``substeps`` other than 1 outside RK4, or a tolerance or
        bound that is not positive.
    """

    integrator: str = "adaptive"
    substeps: int = 1
    rtol: float | None = None
    atol: float | None = None
    max_rate: float = DEFAULT_MAX_RATE

    def __post_init__(self) -> None:
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator={self.integrator!r}; valid: {INTEGRATORS}")
        check_integer("substeps", self.substeps, minimum=1)
        if self.substeps != 1 and self.integrator != "rk4":
            raise ValueError(
                f"substeps={self.substeps!r} is for integrator='rk4'; the "
                f"{self.integrator!r} integrator chooses its own steps (set rtol, atol)"
            )
        adaptive = self.integrator == "adaptive"
        defaults = (ADAPTIVE_RTOL, ADAPTIVE_ATOL) if adaptive else (SOLVE_IVP_RTOL, SOLVE_IVP_ATOL)
        for name, default in zip(("rtol", "atol"), defaults, strict=True):
            value = getattr(self, name)
            value = default if value is None else check_real(name, value, positive=True)
            value = check_tolerance(name, value) if name == "rtol" else value
            object.__setattr__(self, name, value)
        check_real("max_rate", self.max_rate, positive=True)

    @property
    def tolerances(self) -> tuple[float, float]:
        """``(rtol, atol)``, resolved to their defaults."""
        rtol, atol = self.rtol, self.atol
        assert rtol is not None and atol is not None  # resolved in __post_init__
        return rtol, atol
