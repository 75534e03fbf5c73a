"""Baseline docking studies: the controller comparison, the gain tuning and the crosswind case
(``python -m experiments.baselines.compare|tuning|crosswind``; see README.md here)."""
