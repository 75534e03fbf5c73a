"""``refuel bench`` metrics of the receiver plant (no DDS).

* ``plant_step_us``: mean wall time of one control step [µs]: the JSBSim steps of one control
  period, reading the state, and sampling the shared wind field (wake + Dryden turbulence) at
  the CG and the span stations.
* ``plant_rtf``: simulated seconds per wall-clock second of that loop (target: >= 200).
* ``plant_step_calm_us``: the same in calm air (the plant's own cost without the wind field).
* ``plant_jacobian_us``: one complex-step linearisation (A, B) of the NumPy model [µs].
* ``plant_wind_sources``: number of wind sources in the field used for ``plant_step_us``.

The receiver flies trimmed, controls fixed, 40 m behind and 10 m below the tanker's wing, in
the wake's downwash, in episodes of 2 s (reset between episodes is not timed).
"""

from __future__ import annotations

import time

import numpy as np
from refuel_core.constants import FLIGHT_ALTITUDE_M
from refuel_core.records import ActuatorCommand
from refuel_core.tanker import TankerTrack
from refuel_core.wind import WindSource
from refuel_core.wind.field import WindFieldParams, build_wind_field

from refuel_sim_node.jsbsim_plant import InitialCondition, JSBSimPlant, PlantParams
from refuel_sim_node.rigid_body_model import RigidBodyModel
from refuel_sim_node.trim import level_state, trim_numpy

#: Benchmark start: 40 m behind and 10 m below the tanker reference point at t = 0 [m].
_START_NED_M = (-40.0, 0.0, -FLIGHT_ALTITUDE_M + 10.0)
_EPISODE_S = 2.0


def _shared_wind_field() -> tuple[WindSource, int]:
    """The scenario's wake + turbulence field."""
    field = build_wind_field(WindFieldParams(), TankerTrack())
    return field, len(field.sources)


def _time_steps(plant: JSBSimPlant, episodes: int) -> tuple[float, int, float]:
    """Total wall time [s], number of control steps and this process's CPU time [s] over
    ``episodes`` episodes (CPU time is what a step costs on an idle core; wall time also counts
    what other processes take from a shared machine)."""
    steps_per_episode = round(_EPISODE_S / plant.params.control_period_s)
    total = 0.0
    cpu = 0.0
    for _ in range(episodes):
        plant.reset()
        t = plant.trim
        command = ActuatorCommand(t.elevator_rad, 0.0, 0.0, t.throttle)
        step = plant.step
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps_per_episode):
            step(command)
        total += time.perf_counter() - t0
        cpu += time.process_time() - c0
    return total, episodes * steps_per_episode, cpu


def run_benchmarks(quick: bool) -> dict[str, float]:
    """Plant metrics (see the module docstring); ``quick`` runs about a tenth as long."""
    episodes = 1 if quick else 10
    params = PlantParams(initial=InitialCondition(pos_ned_m=_START_NED_M))
    wind, n_sources = _shared_wind_field()
    with JSBSimPlant(params=params, wind=wind) as plant:
        _time_steps(plant, 1)  # warm-up (caches, first trims)
        wall, steps, cpu = _time_steps(plant, episodes)
        period = plant.params.control_period_s
    with JSBSimPlant(params=params) as calm:
        wall_calm, steps_calm, _ = _time_steps(calm, episodes)

    model = RigidBodyModel()
    t = trim_numpy()
    x = level_state(model.aircraft, t.alpha_rad, t.throttle, t.airspeed_mps, t.altitude_m)
    u = np.array([t.elevator_rad, 0.0, 0.0, t.throttle])
    model.jacobians(x, u)
    n_jac = 50 if quick else 500
    t0 = time.perf_counter()
    for _ in range(n_jac):
        model.jacobians(x, u)
    jac_s = (time.perf_counter() - t0) / n_jac

    step_s = wall / steps
    return {
        "plant_step_us": step_s * 1e6,
        "plant_rtf": period / step_s,
        "plant_step_cpu_us": cpu / steps * 1e6,
        "plant_rtf_cpu": period * steps / cpu,
        "plant_step_calm_us": wall_calm / steps_calm * 1e6,
        "plant_jacobian_us": jac_s * 1e6,
        "plant_wind_sources": float(n_sources),
    }
