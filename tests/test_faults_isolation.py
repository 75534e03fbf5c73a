"""Suite 9 (isolation), one trial: graphs on two domains at once with a foreign node on one,
and two graphs started together on one domain; no message crosses, no foreign one acts."""

from __future__ import annotations

from refuel_bringup.cli_errors import EXIT_DOMAIN_BUSY
from refuel_evaluation.faults import isolation
from refuel_evaluation.faults.common import Profile


def test_restated_exit_status_is_the_launchers() -> None:
    assert isolation.EXIT_DOMAIN_BUSY == EXIT_DOMAIN_BUSY


def test_isolation_one_trial() -> None:
    result = isolation.run_suite(Profile.QUICK, 2024, trials=1)
    assert result.passed, result.failures
    figures = result.figures
    assert figures["crossed_messages"] == 0
    assert figures["one_graph_gave_way_on_one_domain"] == 1
    trial = figures["trials"][0]
    assert trial["foreign_run_refused"]["sim_node"] >= trial["intruder_sent"]["command"] > 0
    assert all(e < isolation.SAME_TRAJECTORY_TOL_M for e in trial["trajectory_error_m"].values())
