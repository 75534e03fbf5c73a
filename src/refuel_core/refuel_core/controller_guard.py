"""The per-tick guard around any Controller, shared by the graph's ControllerHost and the
in-process runner (so both treat bad numbers identically).

* the controller is reset on the first valid inputs;
* a non-finite receiver or drogue state is rejected and counted; the controller is not called;
* an exception from the controller becomes status FAILED (a bug must not silence the stream);
* a non-finite command is never passed on: the last finite command (the fallback before the
  first) goes out with status INVALID_OUTPUT.

The fallback is the controller's own :attr:`HasFallbackCommand.fallback_command` when it has one
(the AMPC's trim), else :data:`~refuel_core.records.NEUTRAL_COMMAND`; :func:`fallback_command_of`
is the one rule, so the graph and the in-process runner fall back alike.
"""

from __future__ import annotations

import logging
from typing import Protocol, runtime_checkable

from refuel_core.records import (
    NEUTRAL_COMMAND,
    ActuatorCommand,
    AircraftState,
    Controller,
    ControllerStatus,
    ControlOutput,
    DrogueState,
)

_LOG = logging.getLogger(__name__)


@runtime_checkable
class HasFallbackCommand(Protocol):
    """A controller that names the command to hold before its first finite one."""

    @property
    def fallback_command(self) -> ActuatorCommand:
        """The command held before the first finite output (finite, within limits)."""
        ...


def fallback_command_of(controller: Controller) -> ActuatorCommand:
    """The controller's own fallback command, else the neutral command."""
    if isinstance(controller, HasFallbackCommand):
        return controller.fallback_command
    return NEUTRAL_COMMAND


class ControllerGuard:
    """Wraps ``controller``; :meth:`step` never raises and never returns a non-finite command."""

    def __init__(
        self, controller: Controller, fallback_command: ActuatorCommand | None = None
    ) -> None:
        if not isinstance(controller, Controller):
            raise TypeError(f"{controller!r} does not implement the Controller protocol")
        if fallback_command is None:
            fallback_command = fallback_command_of(controller)
        if not fallback_command.is_finite():
            raise ValueError("fallback_command must be finite")
        self.controller = controller
        self.last_good = fallback_command
        self.rejected_inputs = 0
        self.invalid_outputs = 0
        self.failures = 0
        self._started = False

    def step(self, receiver: AircraftState | None, drogue: DrogueState | None) -> ControlOutput:
        """One guarded tick (``None`` stands for a state that failed conversion)."""
        if receiver is None or drogue is None or not receiver.is_finite() or not drogue.is_finite():
            self.rejected_inputs += 1
            return ControlOutput(
                self.last_good, ControllerStatus.INVALID_INPUT, detail="non-finite input"
            )
        if not self._started:
            self.controller.reset(receiver, drogue)
            self._started = True
        try:
            output = self.controller.step(receiver, drogue)
        except Exception as exc:  # a controller bug must not silence the command stream
            self.failures += 1
            _LOG.error("controller %s raised: %s", self.controller.name, exc)
            return ControlOutput(self.last_good, ControllerStatus.FAILED, detail=str(exc))
        if not output.command.is_finite():
            self.invalid_outputs += 1
            return ControlOutput(
                self.last_good, ControllerStatus.INVALID_OUTPUT, detail="non-finite command"
            )
        self.last_good = output.command
        return output
