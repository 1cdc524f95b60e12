"""Scoring results against ground truth: per-frame layouts now; trajectories and plans later."""
