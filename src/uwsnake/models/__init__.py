"""Models of the underwater snake robot: the full nonlinear and the simplified model."""

from uwsnake.models.chain import ChainMatrices, chain_matrices
from uwsnake.models.full import CURRENT_ADDED_MASS_FORMS, FullModel
from uwsnake.models.layout import StateLayout

__all__ = [
    "CURRENT_ADDED_MASS_FORMS",
    "ChainMatrices",
    "FullModel",
    "StateLayout",
    "chain_matrices",
]
