"""Metrics of simulated runs: tracking, locomotion, direction and path following."""
