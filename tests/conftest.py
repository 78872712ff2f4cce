"""Fixtures shared by the controller tests: the paper's design model and gait.

``tests/oracles`` (the independent formulations the tests compare against) goes on the path, so
that a test anywhere under ``tests/`` imports them by name.
"""

import math
import sys
from pathlib import Path

import pytest

from uwsnake.models.simplified import SimplifiedModel
from uwsnake.params import SnakeParams
from uwsnake.references import LateralUndulation

sys.path.insert(0, str(Path(__file__).resolve().parent / "oracles"))


@pytest.fixture(scope="module")
def design():
    """The paper's robot, simplified model linearised at v_ref = 0.2 m/s (modules may override)."""
    return SimplifiedModel(SnakeParams.paper(), v_ref=0.2)


@pytest.fixture(scope="module")
def gait():
    """The paper's gait (Figs. 3-6): A = pi/10, omega = pi rad/s, beta = pi/4, 8 joints."""
    return LateralUndulation(8, amplitude=math.pi / 10, frequency=math.pi, phase_shift=math.pi / 4)
