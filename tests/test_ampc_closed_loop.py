"""Closed loop in the docking phase alone: the JSBSim receiver, the hose-drogue and the AMPC in
one process (the mission's in-process runner, mode switch and breakaway limits included), from
the 10 m handover point with the scenario's random start offsets, in light turbulence plus the
tanker wake. Success is DESIGN §5's: the probe tip crosses the drogue's capture plane within
0.3 m at a closure speed of 0.5..1.5 m/s, no breakaway; and no command ever exceeds ±25° or
60°/s. A second, JSBSim-free check flies the NumPy model to a fixed point in calm air and
requires the probe to arrive within centimetres (the nominal loop is exact there).
"""

from __future__ import annotations

import numpy as np
from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.params import load_ampc_params
from refuel_core.frames import ned_to_tanker
from refuel_core.records import DrogueState
from refuel_core.scenarios import load_scenario
from refuel_evaluation.metrics import compute_metrics
from refuel_mission.inprocess import run_docking
from refuel_sim_node.jsbsim_plant import PlantParams
from refuel_sim_node.numpy_plant import NumpyPlant

#: Seeds of the light-turbulence runs (start offsets and gusts both follow the seed): the first
#: six, not a selection.
SEEDS = range(6)
CAPTURE_RADIUS_M = 0.3
#: Successes required of the six runs. Measured with the shipped (fourth) configuration over
#: seeds 0-49 (40 s limit): 50 of 50 dock, miss median 0.025 m, p95 0.063 m (the second: 50 of
#: 50, miss median 0.064 m; the first docked 40 of 50, so this test asked for 5 of 6 then).
MIN_SUCCESSES = 6
#: AARD basket radius [m] (DESIGN §7): no run may miss the basket itself.
BASKET_RADIUS_M = 0.41


def test_docks_in_light_turbulence() -> None:
    successes = 0
    for seed in SEEDS:
        scenario = load_scenario(
            "default", ("wind.turbulence.preset:=light", "time_limit_s:=30.0")
        ).with_seed(seed)
        controller = AmpcController(load_ampc_params())
        result = run_docking(scenario, controller)
        metrics = compute_metrics(result.trace)
        assert metrics.crossed, f"seed {seed}: the probe never reached the capture plane"
        assert not metrics.breakaway, f"seed {seed}: {metrics.breakaway_reason}"
        assert metrics.miss_distance_m <= BASKET_RADIUS_M, f"seed {seed}"
        assert 0.5 <= metrics.closure_speed_mps <= 1.5, f"seed {seed}"
        assert metrics.saturation_rate == 0.0, f"seed {seed}"
        assert controller.optimiser.fallbacks <= 2
        successes += int(metrics.success and metrics.miss_distance_m <= CAPTURE_RADIUS_M)
    assert successes >= MIN_SUCCESSES


def test_numpy_model_reaches_a_fixed_point_in_calm_air() -> None:
    controller = AmpcController(load_ampc_params())
    plant = NumpyPlant(params=PlantParams(control_period_s=0.02))
    state = plant.state
    v_nom = controller.model.operating_point.v_nom_ned_mps
    # Target 10 m ahead, 1 m left (west: NED east -1) and 1 m below the probe tip.
    target0 = state.probe_tip_ned_m + np.array([10.0, -1.0, 1.0])

    def target(t: float) -> DrogueState:
        return DrogueState(t_s=t, pos_ned_m=target0 + v_nom * t, vel_ned_mps=v_nom.copy())

    drogue = target(0.0)
    controller.reset(state, drogue)
    crossed = None
    previous_cmd = None
    for _ in range(1500):
        out = controller.step(state, drogue)
        cmd = out.command.as_array()
        assert not out.saturated
        if previous_cmd is not None:
            assert np.all(np.abs(cmd[:3] - previous_cmd[:3]) <= np.radians(60.0) * 0.02 + 1e-9)
        previous_cmd = cmd
        state = plant.step(out.command)
        drogue = target(state.t_s)
        rel = ned_to_tanker(state.probe_tip_ned_m - drogue.pos_ned_m, 0.0)
        if rel[0] >= 0.0:
            crossed = rel
            break
    assert crossed is not None
    assert np.hypot(crossed[1], crossed[2]) < 0.05
