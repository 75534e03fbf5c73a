"""An example refuel plug-in: a proportional docking controller (see examples/README.md)."""

from refuel_example_controller.law import (
    CONTROLLER_NAME,
    ProportionalDockingController,
    ProportionalGains,
    make,
)

__all__ = ["CONTROLLER_NAME", "ProportionalDockingController", "ProportionalGains", "make"]
