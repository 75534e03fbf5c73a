"""Studies of the refuel product: tuning, diagnosis, sensitivity and their results.

Not installed and never imported by anything under ``src/``; run from the repository root as
``python -m experiments.<area>.<tool>`` (each area's README lists its tools).
"""
