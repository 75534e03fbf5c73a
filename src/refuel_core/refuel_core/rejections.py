"""Why an input was refused, and the per-node count of refusals (DESIGN §4: a hostile domain).

Every node admits a lockstep input only when it belongs to its own run, comes from the one
writer allowed to send it and holds numbers that mean something; anything else is refused,
counted by cause and never acted on (a refused command does not use up a lockstep step). The
counts are published on ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``, one status per
node) and end up in the run's bag and summary.

Command plausibility. A command within the actuators' limits is obeyed; one beyond them but
still meaningful (a controller asking for 30° of elevator) is clipped by the actuator and counted
as saturation. A command no actuator could mean — a surface beyond a quarter turn, a throttle
beyond twice its range, or a non-finite number — is refused here, never clipped into full
deflection.
"""

from __future__ import annotations

import enum
import math
from collections import Counter
from collections.abc import Mapping

from refuel_core.records import ActuatorCommand

#: The ROS diagnostics topic (diagnostic_msgs/DiagnosticArray; REP-107's aggregator reads it).
DIAGNOSTICS_TOPIC = "/diagnostics"
#: Marks refuel's own statuses in /diagnostics, and the keys of the counts in them.
DIAGNOSTICS_HARDWARE_ID = "refuel"
REJECTED_TOTAL_KEY = "rejected_total"
REJECTED_CAUSE_PREFIX = "rejected "
#: Largest surface deflection a command may ask for and still be clipped rather than refused
#: [rad]: a quarter turn; the receiver's surfaces stop at 25° (DESIGN §3), so anything beyond
#: 90° is not a deflection any control law means.
MAX_PLAUSIBLE_SURFACE_RAD = math.pi / 2.0
#: Plausible throttle commands [-]: one full range beyond each end of 0..1 (a law's unclipped
#: output may overshoot; 1e9 is not a throttle setting).
MIN_PLAUSIBLE_THROTTLE = -1.0
MAX_PLAUSIBLE_THROTTLE = 2.0


class RejectCause(enum.Enum):
    """Why an input was refused."""

    #: Carries another launch's run identity (another graph on the domain, or a foreign tool).
    FOREIGN_RUN = "foreign_run"
    #: From a writer that has no say on this topic (a command whose source is not the expected
    #: controller).
    WRONG_SOURCE = "wrong_source"
    #: A non-finite number (NaN, +-Inf) where a number is needed.
    NON_FINITE = "non_finite"
    #: Finite but beyond anything the field could mean (see the module docstring).
    IMPLAUSIBLE = "implausible"
    #: For a lockstep step that is not the current one (late, or from the future).
    OUT_OF_STEP = "out_of_step"
    #: Could not be converted at all (wrong frame, short arrays, undecodable).
    MALFORMED = "malformed"


def command_problem(command: ActuatorCommand) -> RejectCause | None:
    """None for a command to obey (clipping to the actuator limits is the plant's business),
    else why it must be refused."""
    if not command.is_finite():
        return RejectCause.NON_FINITE
    surfaces = (command.elevator_rad, command.aileron_rad, command.rudder_rad)
    if any(abs(x) > MAX_PLAUSIBLE_SURFACE_RAD for x in surfaces):
        return RejectCause.IMPLAUSIBLE
    if not MIN_PLAUSIBLE_THROTTLE <= command.throttle <= MAX_PLAUSIBLE_THROTTLE:
        return RejectCause.IMPLAUSIBLE
    return None


class RejectionCounts:
    """Refusals of one node, by (input topic, cause)."""

    def __init__(self) -> None:
        self._counts: Counter[tuple[str, RejectCause]] = Counter()
        #: Bumped on every refusal, so a publisher can tell whether anything changed.
        self.version = 0

    def add(self, topic: str, cause: RejectCause) -> None:
        """Count one refused input on ``topic``."""
        self._counts[(topic, cause)] += 1
        self.version += 1

    def total(self) -> int:
        """All refusals so far."""
        return sum(self._counts.values())

    def by_cause(self) -> dict[str, int]:
        """Refusals per cause (the enum's value), every cause listed."""
        out = {cause.value: 0 for cause in RejectCause}
        for (_topic, cause), n in self._counts.items():
            out[cause.value] += n
        return out

    def as_key_values(self) -> Mapping[str, int]:
        """``"<topic> <cause>" -> count`` for every non-zero pair, sorted (diagnostics values)."""
        return {f"{topic} {cause.value}": n for (topic, cause), n in sorted(
            self._counts.items(), key=lambda item: (item[0][0], item[0][1].value))}
