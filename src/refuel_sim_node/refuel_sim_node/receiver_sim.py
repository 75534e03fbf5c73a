"""The sim node's ROS-free core: the JSBSim plant placed in a scenario's world.

It builds the tanker and the shared wind field from a :class:`~refuel_core.scenario.ScenarioParams`,
places the trimmed receiver so that its probe tip starts at the scenario's offset from the drogue
(tanker frame), and steps it. The node and the in-process mission runner both use this class, so
the two give the same trajectory for the same seed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
import numpy.typing as npt
from refuel_core.frames import dcm_body_to_ned, tanker_to_ned
from refuel_core.records import ActuatorCommand, AircraftState
from refuel_core.scenario import ScenarioParams
from refuel_core.tanker import TankerTrack
from refuel_core.wind import CompositeWind
from refuel_core.wind.field import build_wind_field

from refuel_sim_node.aircraft_params import RECEIVER, ReceiverParams
from refuel_sim_node.jsbsim_plant import InitialCondition, JSBSimPlant, PlantParams

FloatArray = npt.NDArray[np.float64]

#: Corrections of the CG so the probe tip starts on its target (see :meth:`place`).
PLACEMENT_ITERATIONS = 2


#: Builds a plant from (aircraft, plant parameters, wind source).
PlantFactory = Callable[[ReceiverParams, PlantParams, Any], Any]


class ReceiverSimulation:
    """JSBSim receiver in the scenario's wind; a context manager (``close`` is idempotent)."""

    def __init__(
        self,
        scenario: ScenarioParams,
        plant: PlantParams | None = None,
        aircraft: ReceiverParams = RECEIVER,
        plant_factory: PlantFactory | None = None,
    ) -> None:
        """``plant_factory(aircraft, plant_params, wind)`` builds another plant with the
        :class:`JSBSimPlant` interface (diagnostics: the NumPy model or its linearisation);
        None: JSBSim."""
        self.scenario = scenario
        self.tanker: TankerTrack = scenario.tanker()
        self.wind: CompositeWind = build_wind_field(scenario.wind, self.tanker)
        base = plant if plant is not None else PlantParams()
        self.plant_params = replace(base, control_period_s=scenario.control_period_s)
        self.aircraft = aircraft
        factory: PlantFactory = JSBSimPlant if plant_factory is None else plant_factory
        self.plant = factory(aircraft, self.plant_params, self.wind)
        self.step_index = 0
        self.placed = False

    @property
    def t_s(self) -> float:
        """Simulation time of the current state [s]."""
        return self.plant.t_s

    @property
    def state(self) -> AircraftState:
        """Current receiver state."""
        return self.plant.state

    def place(self, drogue_pos_ned_m: npt.ArrayLike, t0_s: float = 0.0) -> AircraftState:
        """Put the trimmed receiver with its probe tip at the scenario's start offset from the
        drogue at ``drogue_pos_ned_m`` (3,) [m], holding formation with the tanker (its ground
        velocity), turned into the local relative wind (see ``InitialCondition.formation``)."""
        drogue = np.asarray(drogue_pos_ned_m, dtype=float).reshape(3)
        if not np.all(np.isfinite(drogue)):
            raise ValueError(f"drogue position must be finite, got {drogue}")
        offset = self.scenario.start_offset_tanker_m()
        probe_target = drogue + tanker_to_ned(offset, self.tanker.track_rad)
        trim = self.plant.trim
        r = dcm_body_to_ned(0.0, trim.theta_rad, self.tanker.track_rad)
        probe_body = np.asarray(self.aircraft.geometry.probe_tip_body_m, dtype=float)
        cg = probe_target - r @ probe_body
        state = self.plant.reset(self._initial(cg), t0_s)
        # The formation attitude depends on the wind at the CG: one correction puts the probe
        # on target (the wind varies little over the metre it moves).
        for _ in range(PLACEMENT_ITERATIONS):
            cg = cg + (probe_target - state.probe_tip_ned_m)
            state = self.plant.reset(self._initial(cg), t0_s)
        self.step_index = 0
        self.placed = True
        return state

    def _initial(self, cg_ned_m: FloatArray) -> InitialCondition:
        return InitialCondition(
            pos_ned_m=(float(cg_ned_m[0]), float(cg_ned_m[1]), float(cg_ned_m[2])),
            airspeed_mps=self.scenario.airspeed_mps,
            heading_rad=self.tanker.track_rad,
            formation=True,
        )

    def trim_command(self) -> ActuatorCommand:
        """Surfaces and throttle of the straight-and-level trim."""
        trim = self.plant.trim
        return ActuatorCommand(trim.elevator_rad, 0.0, 0.0, trim.throttle)

    def step(self, command: ActuatorCommand) -> AircraftState:
        """Advance one control period (a non-finite command is rejected and counted)."""
        state = self.plant.step(command)
        self.step_index += 1
        return state

    def tanker_pose(self, t_s: float) -> tuple[FloatArray, FloatArray]:
        """Tanker reference point (3,) [m] and velocity (3,) [m/s], NED."""
        return self.tanker.position_ned_m(t_s), self.tanker.velocity_ned_mps

    def close(self) -> None:
        """Release JSBSim (idempotent)."""
        self.plant.close()

    def __enter__(self) -> ReceiverSimulation:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
