"""Models of the underwater snake robot: the full nonlinear and the simplified model."""

from uwsnake._lazy import lazy_exports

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
