"""The benchmarks' numpy peer (benchmarks/peers/numpy_model.py) agrees with the model.

The peer is an independent formulation (the dense matrix form of the equations of motion in
plain numpy); the benchmark's "by hand" loop uses it, so it must be the same model: within
1e-8 of uwsnake's right-hand side, relative to the largest entry.
"""

from __future__ import annotations

import pathlib
import sys

import numpy as np
import pytest

from uwsnake import FullModel, SnakeParams

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "benchmarks"))
from peers.numpy_model import NumpyModel  # noqa: E402


@pytest.mark.parametrize(
    ("n_links", "changes", "form"),
    [
        (2, {}, "kelasidi"),
        (9, {}, "kelasidi"),
        (9, {"mu_t": 0.2, "current": (0.15, -0.1)}, "kelasidi"),
        (9, {"mu_t": 0.2, "current": (0.15, -0.1)}, "invariant"),
        (20, {"c_t2": 0.5, "c_n2": 3.0, "current": (-0.2, 0.05)}, "kelasidi"),
    ],
)
def test_numpy_peer_agrees_with_the_model(n_links, changes, form):
    params = SnakeParams.paper().replace(n_links=n_links, **changes)
    model = FullModel(params, current_added_mass=form)
    peer = NumpyModel(params, current_added_mass=form == "kelasidi")
    rng = np.random.default_rng(n_links)
    for _ in range(5):
        x = np.concatenate([rng.uniform(-1.5, 1.5, n_links + 2), rng.normal(0, 2, n_links + 2)])
        u = rng.normal(0.0, 1.0, n_links - 1)
        expected = model.rhs(0.0, x, u)
        got = peer.rhs(0.0, x, u)
        assert np.max(np.abs(got - expected)) <= 1e-8 * np.max(np.abs(expected))


def test_numpy_peer_sees_the_current_term():
    """The rotating-current term is there (the two forms differ), so the check can fail."""
    params = SnakeParams.paper().replace(mu_t=0.2, current=(0.3, 0.0))
    x = np.concatenate([np.linspace(-0.5, 0.5, 11), np.linspace(1.0, -1.0, 11)])
    u = np.zeros(8)
    with_term = NumpyModel(params).rhs(0.0, x, u)
    without = NumpyModel(params, current_added_mass=False).rhs(0.0, x, u)
    assert np.max(np.abs(with_term - without)) > 1e-3
