"""uwsnake: simulation and L1 adaptive control of planar underwater snake robots."""

from importlib.metadata import PackageNotFoundError, version

from uwsnake.models import FullModel, chain_matrices
from uwsnake.models.simplified import SimplifiedModel
from uwsnake.params import SnakeParams
from uwsnake.references.gaits import EelLike, LateralUndulation, Reference
from uwsnake.sim import Result, SimulationDiverged, simulate

try:
    __version__ = version("uwsnake")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = [
    "EelLike",
    "FullModel",
    "LateralUndulation",
    "Reference",
    "Result",
    "SimplifiedModel",
    "SimulationDiverged",
    "SnakeParams",
    "__version__",
    "chain_matrices",
    "simulate",
]
