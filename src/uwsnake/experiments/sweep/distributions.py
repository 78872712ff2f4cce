"""The perturbations of a sweep's samples (the draws: :mod:`uwsnake.experiments.sweep`)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from uwsnake.experiments.scenario import Scenario
from uwsnake.experiments.schema import SCHEMA
from uwsnake.validation import check_integer, check_real

__all__ = ["ADDED_MASS_KEY", "Distribution", "draw_sample", "sample_scenario"]

#: The scenario key the added-mass factor multiplies.
ADDED_MASS_KEY = "plant.added_mass_scale"


@dataclass(frozen=True)
class Distribution:
    """The perturbations of a sweep (see :mod:`uwsnake.experiments.sweep` for the draws).

    Parameters
    ----------
    drag_sigma : float
        Standard deviation of the log of the plant's drag factor (``plant.drag_scale``).
    added_mass_sigma : float
        Standard deviation of the log of the plant's added-mass factor
        (``plant.added_mass_scale``).
    current_speed : float
        Largest ocean-current speed [m/s]; the speed is uniform on ``[0, current_speed)``
        and the direction uniform; 0 leaves ``robot.current`` as the scenario sets it.
    """

    drag_sigma: float = 0.1
    added_mass_sigma: float = 0.1
    current_speed: float = 0.0

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            check_real(name, value, minimum=0.0)

    @property
    def perturbs_added_mass(self) -> bool:
        """Whether the added mass is perturbed (sigma > 0)."""
        return self.added_mass_sigma > 0

    def describe(self) -> list[str]:
        """Return the distribution as Markdown bullet lines.

        Returns
        -------
        list of str
            A line per perturbed quantity, then how each sample is seeded.
        """
        lines = [
            f"- plant drag family (c_t, c_n, c_t2, c_n2, lambda2, lambda3) scaled by "
            f"exp({self.drag_sigma:g} z), z ~ N(0, 1) (`plant.drag_scale`)",
        ]
        if self.perturbs_added_mass:
            lines.append(
                f"- plant added mass (mu_t, mu_n, lambda1) scaled by exp({self.added_mass_sigma:g}"
                f" z'), z' ~ N(0, 1) (`{ADDED_MASS_KEY}`)"
            )
        if self.current_speed > 0:
            lines.append(
                f"- ocean current: speed ~ U[0, {self.current_speed:g}) m/s, direction ~ "
                "U[0, 2 pi) (`robot.current`)"
            )
        lines.append("- run seed (sensor noise, disturbances) ~ U{0, ..., 2^32 - 1} (`seed`)")
        lines.append(
            "- sample i draws from SeedSequence(seed, spawn_key=(i,)) (= SeedSequence(seed)"
            ".spawn(N)[i]); the design model is not perturbed"
        )
        return lines


def draw_sample(distribution: Distribution, seed: int, *, index: int) -> dict:
    """Draw sample ``index`` of a sweep with ``seed``.

    Parameters
    ----------
    distribution : Distribution
        What is perturbed.
    seed : int
        The sweep's seed (>= 0).
    index : int
        The sample (>= 0).

    Returns
    -------
    dict
        ``drag_factor``, ``added_mass_factor`` (1.0 when not perturbed), ``current``
        (``[V_x, V_y]`` [m/s], or None when not perturbed) and ``seed`` (of the run).
    """
    seed = check_integer("seed", seed, minimum=0)
    index = check_integer("index", index, minimum=0)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    z = rng.standard_normal(2)
    u = rng.random(2)
    run_seed = int(rng.integers(0, 2**32))
    current = None
    if distribution.current_speed > 0:
        speed, direction = distribution.current_speed * u[0], 2.0 * math.pi * u[1]
        current = [float(speed * math.cos(direction)), float(speed * math.sin(direction))]
    return {
        "drag_factor": float(math.exp(distribution.drag_sigma * z[0])),
        "added_mass_factor": (
            float(math.exp(distribution.added_mass_sigma * z[1]))
            if distribution.perturbs_added_mass
            else 1.0
        ),
        "current": current,
        "seed": run_seed,
    }


def sample_scenario(scenario: Scenario, sample: dict) -> Scenario:
    """Return ``scenario`` with the perturbations of ``sample`` (from :func:`draw_sample`).

    The same scenario as ``scenario.with_overrides(...)`` of the perturbed keys, made by
    validating only those keys and typing only their tables
    (:meth:`~uwsnake.experiments.scenario.Scenario.with_values`): the rest is done already.

    Parameters
    ----------
    scenario : Scenario
        The sweep's scenario, overrides applied.
    sample : dict
        One sample of :func:`draw_sample`: ``seed``, ``drag_factor``,
        ``added_mass_factor`` and ``current`` ((V_x, V_y) [m/s] or None).

    Returns
    -------
    Scenario
        The sample's scenario: ``seed`` replaced, ``plant.drag_scale`` and the added-mass
        scale multiplied by the factors, ``robot.current`` set if drawn.
    """
    overrides = {
        "seed": sample["seed"],
        "plant.drag_scale": scenario["plant.drag_scale"] * sample["drag_factor"],
    }
    if sample["added_mass_factor"] != 1.0:
        overrides[ADDED_MASS_KEY] = scenario[ADDED_MASS_KEY] * sample["added_mass_factor"]
    if sample["current"] is not None:
        overrides["robot.current"] = list(sample["current"])
    return scenario.with_values(
        {path: SCHEMA[path].validate(value) for path, value in overrides.items()}
    )
