"""Fault-injection suites (issue 18), ROS-free and in process: ``refuel faults`` runs them.

One module per suite (the issue's numbering): :mod:`.command_loss` (1), :mod:`.fuzzing` (4),
:mod:`.qp_failure` (5), :mod:`.solve_time` (6), :mod:`.breakaway_criteria` (7) and
:mod:`.configuration` (10); :mod:`.runner` runs a profile of them and reports one JSON object.
Every trial is seeded from the runner's seed base, so a report can be reproduced.
"""
