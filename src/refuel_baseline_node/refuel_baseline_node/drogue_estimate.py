"""Which drogue a baseline tracks: the one it is given, or the AMPC's estimate of it.

The paper's baselines (fuzzy PID, NDI) track the drogue as it is measured. The AMPC also has a
drogue filter (on a measured drogue) and a drogue predictor over its 2 s horizon, which the paper
does not describe; to compare the control laws on the same information, a baseline can fly on
that same estimate (``drogue_estimate: filtered_predicted`` in
:class:`~refuel_baseline_node.config.BaselineNodeParams`): it then tracks the drogue as the
AMPC's filter and predictor see it ``drogue_lead_s`` ahead.

The estimate itself belongs to the AMPC's package (one implementation, not a copy); this package
only defines the interface it must offer (:class:`DrogueEstimator`) and the wrapper that puts it
in front of a baseline (:class:`EstimatedDrogueController`). Whoever builds a baseline with the
estimate supplies it (``refuel_mission.registry``).
"""

from __future__ import annotations

import enum
from typing import Protocol

from refuel_core.controller_guard import fallback_command_of
from refuel_core.records import (
    ActuatorCommand,
    AircraftState,
    Controller,
    ControlOutput,
    DrogueState,
)


class DrogueEstimate(enum.Enum):
    """The drogue a baseline tracks."""

    #: As measured (the truth, or the scenario's relative navigation): the paper's baselines.
    RAW = "raw"
    #: Through the AMPC's drogue filter and predictor, ``drogue_lead_s`` ahead.
    FILTERED_PREDICTED = "filtered_predicted"


class DrogueEstimator(Protocol):
    """A drogue estimate: restarted with each run, then one estimate per tick."""

    def reset(self, receiver: AircraftState, drogue: DrogueState) -> None:
        """Start a run from these (finite) states."""
        ...

    def estimate(self, receiver: AircraftState, drogue: DrogueState) -> DrogueState:
        """The drogue to track at this tick, from the receiver and the (finite) drogue seen."""
        ...


class EstimatedDrogueController:
    """``inner`` flying on ``estimator``'s drogue instead of the one it is given.

    Keeps ``inner``'s name (its topic and reports) and fallback command. A non-finite drogue
    goes to ``inner`` unchanged, which answers it as it always does (INVALID_INPUT).
    """

    def __init__(self, inner: Controller, estimator: DrogueEstimator) -> None:
        self.inner = inner
        self.estimator = estimator
        self.name = inner.name

    @property
    def fallback_command(self) -> ActuatorCommand:
        """The inner baseline's command before its first finite one."""
        return fallback_command_of(self.inner)

    def reset(self, receiver: AircraftState, drogue: DrogueState) -> None:
        """Restart the estimate, then the baseline on the estimated drogue."""
        self.estimator.reset(receiver, drogue)
        self.inner.reset(receiver, self.estimator.estimate(receiver, drogue))

    def step(self, receiver: AircraftState, drogue: DrogueState) -> ControlOutput:
        """One command of the baseline on the estimated drogue."""
        if not (receiver.is_finite() and drogue.is_finite()):
            return self.inner.step(receiver, drogue)
        return self.inner.step(receiver, self.estimator.estimate(receiver, drogue))


__all__ = ["DrogueEstimate", "DrogueEstimator", "EstimatedDrogueController"]
