"""Figures, the robot drawer, animations and the HTML report."""
