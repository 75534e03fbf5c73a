"""Scenarios: one YAML per scenario, shared by the in-process runner and the node graph.

A scenario is a ``scenario: ros__parameters:`` section (the ROS 2 layout, so every node can read
its own copy of the same file) that fixes the flight condition, the wind field, the start of the
run and which controllers fly. The embedded scenarios live in ``refuel_bringup/scenarios/``
(see refuel_core.scenarios):

* ``default`` - the main job: the paper's scenario (wake + sigma_w = 3.0 m/s), bow wave off;
* ``paper`` - the same, named after the paper;
* ``paper_crosswind`` - the paper's scenario plus the transient crosswind of paper §5.3.2 (group
  ``wind.crosswind``, :mod:`refuel_core.wind.crosswind`), started 16 m behind the drogue;
* ``realistic`` - with the receiver's bow wave and the ``modest`` relative navigation
  (group ``sensing``, :mod:`refuel_core.sensing`): noise and one period of latency;
* ``light`` and ``severe`` - the paper's scenario in MIL-F-8785C light (1.13 m/s) or severe
  (6.44 m/s) turbulence at 6000 m (presets of :mod:`refuel_core.wind.dryden`);
* ``calm`` - no wake, no turbulence (debugging).

docs/scenarios.md lists every scenario with its random variables.

The run's random draws (start offsets, turbulence seed) come from one ``seed``: the same seed
gives the same run in process and through the graph.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from refuel_core.constants import FLIGHT_AIRSPEED_MPS, FLIGHT_ALTITUDE_M, HANDOVER_RANGE_M
from refuel_core.params import load_params, param
from refuel_core.sensing import SensingParams
from refuel_core.tanker import TankerTrack
from refuel_core.wind.field import WindFieldParams

FloatArray = npt.NDArray[np.float64]

#: Name of the YAML section every scenario file uses.
SCENARIO_SECTION = "scenario"
#: Offset added to a run's seed for the turbulence field, so start offsets and gusts are
#: independent draws of the same seed.
TURBULENCE_SEED_STRIDE = 7919


class MissionPhase(enum.Enum):
    """Which part of the approach a run flies."""

    FULL = "full"  # rendezvous from the observation area, then docking
    DOCKING = "docking"  # start at the handover point, docking controller only


@dataclass(frozen=True)
class ScenarioParams:
    """A run's world and start condition (YAML section ``scenario``)."""

    name: str = param("default", "scenario name (reports, bag names)")
    seed: int = param(0, "seed of every random draw of the run", low=0)
    phase: MissionPhase = param(MissionPhase.DOCKING, "full approach or docking phase only")
    control_period_s: float = param(0.02, "lockstep control period [s]", low=1e-3, high=0.2)
    time_limit_s: float = param(60.0, "run time limit [s]", low=1.0, high=3600.0)
    altitude_m: float = param(
        FLIGHT_ALTITUDE_M, "tanker altitude [m] (paper §5)", low=0.0, high=11000.0
    )
    airspeed_mps: float = param(
        FLIGHT_AIRSPEED_MPS, "tanker true airspeed [m/s] (paper §5)", low=50.0, high=300.0
    )
    tanker_track_rad: float = param(
        0.0, "tanker ground track, clockwise from north [rad]", low=-7.0, high=7.0
    )
    wind: WindFieldParams = param(WindFieldParams(), "shared wind field")
    bow_wave_enabled: bool = param(
        False, "receiver bow wave on the drogue (off reproduces the paper)"
    )
    sensing: SensingParams = param(
        SensingParams(), "the drogue as the controllers see it (refuel_core.sensing)"
    )
    rendezvous_start_tanker_m: tuple[float, ...] = param(
        [-50.0, 0.0, -10.0],
        "probe start relative to the drogue, tanker frame (paper §5: 50 m behind and below) [m]",
    )
    docking_start_tanker_m: tuple[float, ...] = param(
        [-HANDOVER_RANGE_M, 0.0, 0.0],
        "probe start relative to the drogue for the docking phase [m]",
    )
    start_spread_tanker_m: tuple[float, ...] = param(
        [1.0, 1.0, 1.0], "standard deviation of the random start offset per axis [m]", low=0.0
    )
    docking_controller: str = param("ampc", "controller flying the docking phase")

    def __post_init__(self) -> None:
        for name in (
            "rendezvous_start_tanker_m",
            "docking_start_tanker_m",
            "start_spread_tanker_m",
        ):
            if len(getattr(self, name)) != 3:
                raise ValueError(f"{name} must have 3 elements (X fwd, Y left, Z up)")
        if self.docking_start_tanker_m[0] >= 0.0 or self.rendezvous_start_tanker_m[0] >= 0.0:
            raise ValueError("start offsets must be behind the drogue (negative X)")

    def with_seed(self, seed: int) -> ScenarioParams:
        """The same scenario with another seed; the turbulence seed follows it."""
        turbulence = replace(self.wind.turbulence, seed=seed * TURBULENCE_SEED_STRIDE + 1)
        return replace(self, seed=seed, wind=replace(self.wind, turbulence=turbulence))

    def tanker(self) -> TankerTrack:
        """The kinematic tanker of this scenario."""
        return TankerTrack(
            airspeed_mps=self.airspeed_mps,
            altitude_m=self.altitude_m,
            track_rad=self.tanker_track_rad,
        )

    def start_offset_tanker_m(self) -> FloatArray:
        """Probe start (3,) relative to the drogue in the tanker frame, drawn from the seed."""
        rng = np.random.default_rng(self.seed)
        nominal = (
            self.rendezvous_start_tanker_m
            if self.phase is MissionPhase.FULL
            else self.docking_start_tanker_m
        )
        spread = np.asarray(self.start_spread_tanker_m)
        offset = np.asarray(nominal) + rng.normal(size=3) * spread
        # Keep the start behind the drogue whatever the draw.
        offset[0] = min(offset[0], nominal[0] + 2.0 * spread[0], -1.0)
        return offset


def load_scenario_file(path: str | Path, overrides: tuple[str, ...] = ()) -> ScenarioParams:
    """Load a scenario YAML (section ``scenario``) with ``name:=value`` overrides.

    The file must hold a ``scenario: ros__parameters:`` section: an empty file, or one without
    that section, raises :class:`~refuel_core.params.ParameterError` naming the file instead of
    flying the code defaults (a node's params file, by contrast, may hold only other nodes').
    """
    params = load_params(
        ScenarioParams,
        SCENARIO_SECTION,
        params_file=path,
        overrides=overrides,
        require_section=True,
    )
    # The turbulence seed always follows the run seed (see ScenarioParams.with_seed).
    return params.with_seed(params.seed)


__all__ = ["MissionPhase", "ScenarioParams", "load_scenario_file"]
