"""uwsnake: simulation and L1 adaptive control of planar underwater snake robots.

The names below are loaded on first use (PEP 562), so ``import uwsnake`` stays cheap: numba,
python-control, scipy.signal and matplotlib load only when something needs them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from uwsnake._lazy import lazy_exports

if TYPE_CHECKING:  # what a type checker reads; at run time the names load lazily
    from uwsnake.models.chain import chain_matrices as chain_matrices
    from uwsnake.models.full import FullModel as FullModel
    from uwsnake.models.simplified import SimplifiedModel as SimplifiedModel
    from uwsnake.params import SnakeParams as SnakeParams
    from uwsnake.references.gaits import EelLike as EelLike
    from uwsnake.references.gaits import LateralUndulation as LateralUndulation
    from uwsnake.references.gaits import Reference as Reference
    from uwsnake.sim.planner import simulate as simulate
    from uwsnake.sim.result import Result as Result
    from uwsnake.sim.simulation import SimulationDiverged as SimulationDiverged

_load, __dir__, _NAMES = lazy_exports(
    __name__,
    {
        "EelLike": "uwsnake.references.gaits",
        "FullModel": "uwsnake.models.full",
        "LateralUndulation": "uwsnake.references.gaits",
        "Reference": "uwsnake.references.gaits",
        "Result": "uwsnake.sim.result",
        "SimplifiedModel": "uwsnake.models.simplified",
        "SimulationDiverged": "uwsnake.sim.simulation",
        "SnakeParams": "uwsnake.params",
        "chain_matrices": "uwsnake.models.chain",
        "simulate": "uwsnake.sim.planner",
    },
)
__all__ = [*_NAMES, "__version__"]


def __getattr__(name: str):
    """Load a public name, or ``__version__``, on first use."""
    if name != "__version__":
        return _load(name)
    from importlib.metadata import PackageNotFoundError, version

    try:
        value = version("uwsnake")
    except PackageNotFoundError:  # running from a source tree without installation
        value = "0.0.0+unknown"
    globals()["__version__"] = value
    return value
