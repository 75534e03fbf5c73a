"""Lockstep helpers shared by the refuel nodes (DESIGN §4).

Each control period runs sim -> drogue -> controllers -> mode switch -> sim, every message
carrying the step index it belongs to. Two rules make this robust to start-up races and lost
samples without a fixed sleep:

* the sim node re-publishes the current step after a wall-clock pause (``resend_after_s``);
* every other node computes each step once and, when the same step arrives again, re-publishes
  what it computed (so a controller's state is never advanced twice by a duplicate).

:class:`StepOutputs` implements the second rule and stamps every output with the node's run
identity; :class:`InputGate` admits only inputs of the node's own run and counts the others
(:mod:`refuel_core.rejections`); :class:`RejectionReporter` publishes the counts on
``/diagnostics``.
"""

from __future__ import annotations

from typing import Any

from refuel_core.rejections import (
    DIAGNOSTICS_HARDWARE_ID,
    DIAGNOSTICS_TOPIC,
    REJECTED_CAUSE_PREFIX,
    REJECTED_TOTAL_KEY,
    RejectCause,
    RejectionCounts,
)
from refuel_msgs_py.convert import header as header_msg
from refuel_msgs_py.gen.diagnostic_msgs import DiagnosticArray, DiagnosticStatus, KeyValue

from refuel_graph import qos
from refuel_graph.runtime import Node, Publisher

#: Wall-clock period of the rejection report [s] (it is also sent when the node closes).
REPORT_PERIOD_S = 1.0


class StepOutputs:
    """The messages a node published for its latest step, for replay on a duplicate input.

    ``run_id`` (the node's :attr:`~refuel_graph.runtime.Node.run_id`) is stamped on every output
    that has a ``run_id`` field (the refuel_msgs types)."""

    def __init__(self, run_id: int = 0) -> None:
        self.run_id = run_id
        self.step = -1
        self._outputs: list[tuple[Publisher, Any]] = []
        #: Inputs that repeated an already computed step (answered by replay).
        self.replays = 0

    def is_done(self, step: int) -> bool:
        """True when ``step`` was already computed (a duplicate or an older step)."""
        return step <= self.step

    def replay(self, step: int) -> None:
        """Re-publish the outputs of ``step`` if it is the latest; older steps are ignored."""
        if step == self.step:
            self.replays += 1
            for publisher, msg in self._outputs:
                publisher.publish(msg)

    def publish(
        self,
        step: int,
        outputs: list[tuple[Publisher, Any]],
        once: list[tuple[Publisher, Any]] | None = None,
    ) -> None:
        """Publish the outputs computed for ``step`` and remember them for replay; ``once``
        (events: a breakaway, a capture) goes out now and is never replayed, so a duplicate
        input cannot record the same event twice."""
        self.step = step
        self._outputs = outputs
        for publisher, msg in [*outputs, *(once or [])]:
            if hasattr(msg, "run_id"):
                msg.run_id = self.run_id
            publisher.publish(msg)


class InputGate:
    """Admits the inputs of the node's own run; counts every refusal by topic and cause."""

    def __init__(self, node: Node, counts: RejectionCounts | None = None) -> None:
        self.run_id = node.run_id
        self.counts = counts if counts is not None else RejectionCounts()

    def admit(self, topic: str, msg: Any) -> bool:
        """True when ``msg`` (a refuel_msgs message) belongs to this run; else counted."""
        if int(msg.run_id) != self.run_id:
            self.counts.add(topic, RejectCause.FOREIGN_RUN)
            return False
        return True

    def reject(self, topic: str, cause: RejectCause) -> None:
        """Count an input refused for another reason."""
        self.counts.add(topic, cause)


def diagnostics_msg(node_name: str, counts: RejectionCounts, t_s: float) -> DiagnosticArray:
    """One DiagnosticStatus for ``node_name``: WARN when anything was refused, with the total,
    the count per cause and per ``"<topic> <cause>"`` as key/values."""
    total = counts.total()
    values = [KeyValue(key=REJECTED_TOTAL_KEY, value=str(total))]
    values += [KeyValue(key=f"{REJECTED_CAUSE_PREFIX}{cause}", value=str(n))
               for cause, n in counts.by_cause().items()]
    values += [KeyValue(key=key, value=str(n)) for key, n in counts.as_key_values().items()]
    return DiagnosticArray(
        header=header_msg(t_s),
        status=[
            DiagnosticStatus(
                level=DiagnosticStatus.WARN if total else DiagnosticStatus.OK,
                name=node_name,
                message=f"{total} inputs rejected" if total else "no input rejected",
                hardware_id=DIAGNOSTICS_HARDWARE_ID,
                values=values,
            )
        ],
    )


class RejectionReporter:
    """Publishes a node's rejection counts on ``/diagnostics`` every :data:`REPORT_PERIOD_S`
    of wall time when they changed, and once more when the node closes (the last report is
    the run's total)."""

    def __init__(self, node: Node, counts: RejectionCounts) -> None:
        self.node = node
        self.counts = counts
        self.sim_time_s = 0.0
        self._sent_version = -1
        self._pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, qos.RUN_STREAM)
        node.create_timer(REPORT_PERIOD_S, self._on_tick)
        node.add_shutdown_callback(self.publish)

    def _on_tick(self) -> None:
        if self.counts.version != self._sent_version:
            self.publish()

    def publish(self) -> None:
        """Send the counts now."""
        self._sent_version = self.counts.version
        self._pub.publish(diagnostics_msg(self.node.name, self.counts, self.sim_time_s))
