"""The AMPC's study tools (experiments/ampc): the tuner's draws and overrides, the linearised
plant of the tracking probe, and the steady-drogue world of ``diagnose --mode steady``."""

from __future__ import annotations

import numpy as np
from refuel_ampc_node.params import AmpcParams, load_ampc_params
from refuel_core.frames import ned_to_tanker
from refuel_core.records import ActuatorCommand
from refuel_core.scenarios import load_scenario
from refuel_sim_node.jsbsim_plant import PlantParams
from refuel_sim_node.numpy_plant import NumpyPlant

from experiments.ampc import tune
from experiments.ampc.diagnose import steady_drogue_scenario
from experiments.ampc.drogue_record import record_drogue
from experiments.ampc.linearised_plant import LinearisedPlant
from experiments.ampc.tracking_probe import probe

#: Seed of the tuner draws sampled here.
RNG_SEED = 3


def test_tuner_overrides_load_as_the_drawn_values() -> None:
    shipped = AmpcParams()
    base = {name: [float(v) for v in getattr(shipped, name)]
            for name in ("q_position", "q_velocity", "q_body", "r_increment",
                         "reference_error_limit_m")}
    values = {"q_position[1]": 7.5, "q_body[6]": 123.0, "closure_gate_radius_m": 0.42,
              "bank_feedforward": 1.0, "sideslip_reference": 0.0}
    params = load_ampc_params(overrides=tuple(tune.overrides_for(values, base)))
    assert params.q_position == (shipped.q_position[0], 7.5, shipped.q_position[2])
    assert params.q_body[6] == 123.0 and params.q_body[7] == shipped.q_body[7]
    assert params.closure_gate_radius_m == 0.42
    assert params.bank_feedforward and not params.sideslip_reference


def test_tuner_draws_stay_in_their_bounds() -> None:
    rng = np.random.default_rng(RNG_SEED)
    shipped = AmpcParams()
    for dim in tune.SEARCH_SPACE:
        centre = tune.shipped_value(shipped, dim.name)
        for _ in range(50):
            wide = dim.sample(rng)
            local = dim.sample(rng, centre, 3.0)
            if dim.switch:
                assert wide in (0.0, 1.0) and local == centre
            else:
                assert dim.low <= wide <= dim.high
                assert dim.low <= local <= dim.high
                if centre > 0.0:
                    assert centre / 3.0 - 1e-12 <= local <= centre * 3.0 + 1e-12


def test_tuner_refuses_evaluation_seeds(tmp_path: object) -> None:
    assert tune.main(["--first-seed", "0", "--draws", "1", "--out", str(tmp_path)]) == 2
    assert tune.score(10, 4) == 8.0


def test_linearised_plant_matches_the_model_for_small_inputs() -> None:
    params = PlantParams(control_period_s=0.02)
    with NumpyPlant(params=params) as full, LinearisedPlant(params=params) as lin:
        trim = full.trim
        for k in range(100):
            aileron = np.radians(1.0) if k < 25 else 0.0
            cmd = ActuatorCommand(trim.elevator_rad, aileron, 0.0, trim.throttle)
            a, b = full.step(cmd), lin.step(cmd)
        # A 1-degree, 0.5 s aileron pulse: after 2 s the two agree to centimetres.
        assert np.max(np.abs(a.probe_tip_ned_m - b.probe_tip_ned_m)) < 0.05
        assert abs(a.euler_rad[0] - b.euler_rad[0]) < np.radians(0.2)
        assert abs(a.euler_rad[0]) > np.radians(1.0)  # the pulse did roll the aircraft


def test_probe_on_its_own_linear_model_tracks_and_reports() -> None:
    params = load_ampc_params(overrides=("relinearise:=false", "closure_gate_radius_m:=0.01",
                                         "closure_gate_window_m:=[6.0, 5.0]"))
    result = probe(params, "linear", 0.5, 0.0, 14.0)
    assert result["diverged"] == 0.0
    # An LTI MPC on its own model with perfect preview: a 0.5 m swing is tracked (RMS below
    # the 0.35 m of not following it at all), and the loop stays level within a few degrees.
    assert result["rms_y_m"] < 0.35
    assert result["max_bank_deg"] < 10.0


def test_steady_drogue_world_has_no_turbulence_and_a_still_drogue() -> None:
    scenario = load_scenario("default").with_seed(1000)
    steady = steady_drogue_scenario(scenario)
    assert not steady.wind.turbulence_enabled and steady.wind.wake_enabled
    assert steady.seed == scenario.seed
    moving = record_drogue(scenario, 12.0)
    still = record_drogue(steady, 12.0)
    settle = moving.t_s >= 4.0

    def lateral_std(rec_pos: np.ndarray) -> float:
        rel = rec_pos[settle] - rec_pos[settle].mean(axis=0)
        return float(np.std(ned_to_tanker(rel, scenario.tanker_track_rad)[:, 1]))

    assert lateral_std(still.pos_ned_m) < 0.05 * lateral_std(moving.pos_ned_m)
