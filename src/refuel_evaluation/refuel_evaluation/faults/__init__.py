"""Fault-injection suites (issue 18): ``refuel faults`` runs them.

One module per suite (the issue's numbering): :mod:`.command_loss` (1), :mod:`.node_killed`
(2), :mod:`.message_loss` (3), :mod:`.fuzzing` and :mod:`.node_fuzzing` (4), :mod:`.qp_failure`
(5), :mod:`.solve_time` (6), :mod:`.breakaway_criteria` (7), :mod:`.recorder_integrity` (8),
:mod:`.isolation` (9) and :mod:`.configuration` (10); :mod:`.runner` runs a profile of them and
reports one JSON object. Most run in process; 2, 8 and 9 run real processes over DDS (the
``refuel`` executable, the recorder node), each on its own private loopback domain.
Every trial is seeded from the runner's seed base, so a report can be reproduced.
"""
