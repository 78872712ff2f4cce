"""Models of the underwater snake robot: the full nonlinear and the simplified model."""

from typing import TYPE_CHECKING

from uwsnake._lazy import lazy_exports

if TYPE_CHECKING:  # what a type checker reads; at run time the names load lazily
    from uwsnake.models.chain import ChainMatrices as ChainMatrices
    from uwsnake.models.chain import chain_matrices as chain_matrices
    from uwsnake.models.full import CURRENT_ADDED_MASS_FORMS as CURRENT_ADDED_MASS_FORMS
    from uwsnake.models.full import FullModel as FullModel
    from uwsnake.models.layout import StateLayout as StateLayout

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "CURRENT_ADDED_MASS_FORMS": "uwsnake.models.full",
        "ChainMatrices": "uwsnake.models.chain",
        "FullModel": "uwsnake.models.full",
        "StateLayout": "uwsnake.models.layout",
        "chain_matrices": "uwsnake.models.chain",
    },
)
