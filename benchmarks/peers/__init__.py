"""Peers of the benchmarks: what a competent user writes without uwsnake.

``numpy_model.py``: the full model's right-hand side in vectorised plain numpy, from the
matrix form of the equations of motion (the paper's App. A, Kelasidi et al. 2014), sharing
no code with uwsnake's kernel. ``tests/test_peers.py`` holds it to the model within 1e-8.
"""
