"""Evaluation against ground truth: trajectories, coverage, map quality; sweeps and tables."""
