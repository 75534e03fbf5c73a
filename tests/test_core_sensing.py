"""Relative navigation (refuel_core.sensing): the truth passes untouched; otherwise the
measurement of step k is the receiver's own state of k plus the drogue's state *relative to the
receiver* of k - delay, plus white noise of the configured sigma, the hose points shifted with
the drogue, drawn per step (the same answer twice, the same in every process for a seed); bad
parameters are refused naming the field."""

from __future__ import annotations

import numpy as np
import pytest
from refuel_core.params import ParameterError, load_params
from refuel_core.records import AircraftState, DrogueState
from refuel_core.sensing import PRESET_VALUES, RelativeNavigation, SensingParams, SensingPreset

PERIOD_S = 0.02
STEPS = 4000
#: Ground speed of both aircraft [m/s]: an absolute position one period late is 2.4 m off.
GROUND_SPEED_MPS = 120.0


def _truth(step: int) -> DrogueState:
    """A drogue flying north at the ground speed, swinging sideways."""
    t = step * PERIOD_S
    pos = np.array([GROUND_SPEED_MPS * t, np.sin(t), -3.0])
    vel = np.array([GROUND_SPEED_MPS, np.cos(t), 0.0])
    points = np.array([pos + [20.0, 0.0, -3.0], pos + [1.0, 0.0, -0.2], pos])
    return DrogueState(t, pos, vel, 5000.0, points)


def _receiver(step: int) -> AircraftState:
    """The receiver 10 m behind the drogue, closing at 1 m/s; probe tip 3 m ahead of its CG."""
    t = step * PERIOD_S
    cg = np.array([GROUND_SPEED_MPS * t - 13.0 + t, 0.0, -3.0])
    vel = np.array([GROUND_SPEED_MPS + 1.0, 0.0, 0.0])
    z = np.zeros(3)
    return AircraftState(t, cg, vel, z, z, z, 120.0, 0.0, 0.0, z, 0.3, z, cg + [3.0, 0.0, 0.0])


def _relative_source(k: int, delay: int) -> tuple[np.ndarray, np.ndarray]:
    """The noise-free measurement of step k: own state of k plus the relative state of k - d."""
    j = max(k - delay, 0)
    pos = _receiver(k).probe_tip_ned_m + _truth(j).pos_ned_m - _receiver(j).probe_tip_ned_m
    vel = _receiver(k).vel_ned_mps + _truth(j).vel_ned_mps - _receiver(j).vel_ned_mps
    return pos, vel


def test_the_truth_preset_passes_the_state_through() -> None:
    nav = RelativeNavigation(SensingParams(), PERIOD_S, seed=1)
    state = _truth(5)
    assert nav.is_truth and nav.measure(state, 5, _receiver(5)) is state
    assert nav.measure(None, 6, _receiver(6)) is None


def test_modest_noise_and_latency_have_the_configured_size() -> None:
    params = SensingParams(preset=SensingPreset.MODEST)
    pos_sigma, vel_sigma, latency = PRESET_VALUES[SensingPreset.MODEST]
    nav = RelativeNavigation(params, PERIOD_S, seed=7)
    assert nav.delay_steps == round(latency / PERIOD_S) == 1
    d_pos, d_vel, d_points = [], [], []
    for k in range(STEPS):
        measured = nav.measure(_truth(k), k, _receiver(k))
        assert measured is not None
        assert measured.t_s == _truth(k).t_s
        pos, vel = _relative_source(k, nav.delay_steps)
        d_pos.append(measured.pos_ned_m - pos)
        d_vel.append(measured.vel_ned_mps - vel)
        d_points.append(measured.hose_points_ned_m - measured.pos_ned_m)
    err_pos, err_vel = np.array(d_pos), np.array(d_vel)
    # 4000 samples per axis: the sample sigma is within 5 % of the truth at > 99.9 %; the mean
    # holds no 2.4 m lag of the absolute position, only the noise's.
    assert np.allclose(err_pos.std(axis=0), pos_sigma, rtol=0.05)
    assert np.allclose(err_vel.std(axis=0), vel_sigma, rtol=0.05)
    assert np.all(np.abs(err_pos.mean(axis=0)) < 4 * pos_sigma / np.sqrt(STEPS))
    # White: no correlation from one step to the next.
    assert abs(np.corrcoef(err_pos[1:, 0], err_pos[:-1, 0])[0, 1]) < 0.06
    # The hose moves with the drogue, so the drogue's axis is seen undisturbed.
    shape = _truth(0).hose_points_ned_m - _truth(0).pos_ned_m
    assert np.allclose(np.array(d_points), shape[None], atol=1e-9)


def test_a_step_gives_the_same_measurement_twice_and_across_instances() -> None:
    params = SensingParams(preset=SensingPreset.POOR)
    a, b = (RelativeNavigation(params, PERIOD_S, seed=3) for _ in range(2))
    other = RelativeNavigation(params, PERIOD_S, seed=4)
    for k in range(12):
        first = a.measure(_truth(k), k, _receiver(k))
        again = a.measure(_truth(k), k, _receiver(k))
        fresh = b.measure(_truth(k), k, _receiver(k))
        assert first is not None and again is not None and fresh is not None
        assert np.array_equal(first.pos_ned_m, again.pos_ned_m)
        assert np.array_equal(first.pos_ned_m, fresh.pos_ned_m)
    seen = other.measure(_truth(11), 11, _receiver(11))
    assert seen is not None and not np.array_equal(seen.pos_ned_m, fresh.pos_ned_m)


def test_latency_delays_the_relative_state_not_the_absolute_one() -> None:
    nav = RelativeNavigation(SensingParams(position_noise_m=0.0, velocity_noise_mps=0.0,
                                           latency_s=0.061), PERIOD_S, seed=0)
    assert nav.delay_steps == 3 and not nav.is_truth
    for k in range(40):
        measured = nav.measure(_truth(k), k, _receiver(k))
        assert measured is not None
        pos, vel = _relative_source(k, 3)
        assert np.allclose(measured.pos_ned_m, pos, atol=1e-9)
        assert np.allclose(measured.vel_ned_mps, vel, atol=1e-12)
        # Along the track the measurement is where the drogue is (the same ground speed),
        # across it the swing of three periods ago.
        if k >= 3:
            assert abs(measured.pos_ned_m[0] - _truth(k).pos_ned_m[0]) < 0.1
            assert measured.pos_ned_m[1] == pytest.approx(_truth(k - 3).pos_ned_m[1], abs=1e-9)


def test_a_missing_state_gives_no_measurement_while_it_is_needed() -> None:
    nav = RelativeNavigation(SensingParams(latency_s=0.04), PERIOD_S, seed=0)
    # Step 0 rests on itself: it needs no receiver (drogue_node announces it before one).
    assert nav.measure(_truth(0), 0, None) is not None
    # Two steps of delay: steps 1 and 2 rest on step 0 (whose receiver was never seen), step 3
    # on the missing drogue of step 1, step 4 on step 2.
    assert nav.measure(None, 1, _receiver(1)) is None
    assert nav.measure(_truth(2), 2, _receiver(2)) is None
    assert nav.measure(_truth(3), 3, _receiver(3)) is None
    assert nav.measure(_truth(4), 4, _receiver(4)) is not None
    assert nav.measure(_truth(5), 5, None) is None


@pytest.mark.parametrize(("override", "field"), [
    ("sensing.position_noise_m:=-0.1", "sensing.position_noise_m"),
    ("sensing.latency_s:=5.0", "sensing.latency_s"),
    ("sensing.preset:=perfect", "sensing.preset"),
    ("sensing.bias_m:=0.1", "sensing.bias_m"),
])
def test_bad_sensing_parameters_name_the_field(override: str, field: str) -> None:
    from refuel_core.scenario import SCENARIO_SECTION, ScenarioParams

    with pytest.raises(ParameterError, match=field.replace(".", r"\.")):
        load_params(ScenarioParams, SCENARIO_SECTION, overrides=(override,))


def test_explicit_values_replace_the_preset_one_by_one() -> None:
    params = SensingParams(preset=SensingPreset.POOR, latency_s=0.0)
    pos, vel, _ = PRESET_VALUES[SensingPreset.POOR]
    assert params.resolved() == (pos, vel, 0.0)
    with pytest.raises(ValueError, match="control_period_s"):
        RelativeNavigation(params, 0.0, seed=0)


def test_the_launch_feeds_the_controllers_the_measured_drogue_only_when_sensed() -> None:
    """The realistic scenario (modest sensing) remaps the docking controller's /drogue/state
    onto drogue_node's /drogue/measured and tells the AMPC its drogue is measured; the default
    scenario (the truth) does neither, so its graph is the one every figure was flown on."""
    from pathlib import Path

    from refuel_ampc_node.params import scenario_overrides
    from refuel_bringup.scenario import mission_launch
    from refuel_core.scenarios import load_scenario

    for name, sensed in (("realistic", True), ("default", False)):
        scenario = load_scenario(name, ())
        launch = mission_launch(scenario, Path(f"{name}.yaml"))
        ampc = next(n for n in launch.nodes if n.name == "ampc_node")
        assert dict(ampc.parameters)["drogue_measured"] is sensed
        assert (("/drogue/state", "/drogue/measured") in ampc.remaps) is sensed
        assert f"drogue_measured:={str(sensed).lower()}" in scenario_overrides(scenario)
        # The mode switch and the sim keep the truth.
        for other in ("mode_switch_node", "sim_node"):
            assert next(n for n in launch.nodes if n.name == other).remaps == ()


def test_a_full_mission_remaps_the_rendezvous_controller_too() -> None:
    """In a full mission with sensing, the SAC node sees the measured drogue as well."""
    from pathlib import Path

    from refuel_bringup.scenario import mission_launch
    from refuel_core.scenarios import load_scenario

    sensed = load_scenario("full", ("sensing.preset:=modest",))
    launch = mission_launch(sensed, Path("full.yaml"))
    sac = next(n for n in launch.nodes if n.name == "sac_node")
    assert ("/drogue/state", "/drogue/measured") in sac.remaps
    truth = mission_launch(load_scenario("full", ()), Path("full.yaml"))
    assert next(n for n in truth.nodes if n.name == "sac_node").remaps == ()
