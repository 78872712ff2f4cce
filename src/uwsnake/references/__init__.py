"""Reference generators: gaits, heading schedules, line-of-sight guidance, angles."""
