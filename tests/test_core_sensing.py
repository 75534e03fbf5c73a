"""Relative navigation (refuel_core.sensing): the truth passes untouched; otherwise the
measurement of step k is the truth of k - delay plus white noise of the configured sigma, the
hose points shifted with the drogue, drawn per step (the same answer twice, the same in every
process for a seed); bad parameters are refused naming the field."""

from __future__ import annotations

import numpy as np
import pytest
from refuel_core.params import ParameterError, load_params
from refuel_core.records import DrogueState
from refuel_core.sensing import PRESET_VALUES, RelativeNavigation, SensingParams, SensingPreset

PERIOD_S = 0.02
STEPS = 4000


def _truth(step: int) -> DrogueState:
    """A drogue moving at 120 m/s north whose state encodes its step."""
    t = step * PERIOD_S
    pos = np.array([120.0 * t, 0.1 * step, -3.0])
    points = np.array([pos + [20.0, 0.0, -3.0], pos + [1.0, 0.0, -0.2], pos])
    return DrogueState(t, pos, np.array([120.0, 0.0, 0.0]), 5000.0, points)


def test_the_truth_preset_passes_the_state_through() -> None:
    nav = RelativeNavigation(SensingParams(), PERIOD_S, seed=1)
    state = _truth(5)
    assert nav.is_truth and nav.measure(state, 5) is state
    assert nav.measure(None, 6) is None


def test_modest_noise_and_latency_have_the_configured_size() -> None:
    params = SensingParams(preset=SensingPreset.MODEST)
    pos_sigma, vel_sigma, latency = PRESET_VALUES[SensingPreset.MODEST]
    nav = RelativeNavigation(params, PERIOD_S, seed=7)
    assert nav.delay_steps == round(latency / PERIOD_S) == 1
    d_pos, d_vel, d_points = [], [], []
    for k in range(STEPS):
        measured = nav.measure(_truth(k), k)
        assert measured is not None
        source = _truth(max(k - nav.delay_steps, 0))
        # The measurement keeps its time of validity: the delayed state's.
        assert measured.t_s == source.t_s
        d_pos.append(measured.pos_ned_m - source.pos_ned_m)
        d_vel.append(measured.vel_ned_mps - source.vel_ned_mps)
        d_points.append(measured.hose_points_ned_m - source.hose_points_ned_m)
    pos, vel = np.array(d_pos), np.array(d_vel)
    # 4000 samples per axis: the sample sigma is within 5 % of the truth at > 99.9 %.
    assert np.allclose(pos.std(axis=0), pos_sigma, rtol=0.05)
    assert np.allclose(vel.std(axis=0), vel_sigma, rtol=0.05)
    assert np.all(np.abs(pos.mean(axis=0)) < 4 * pos_sigma / np.sqrt(STEPS))
    # White: no correlation from one step to the next.
    assert abs(np.corrcoef(pos[1:, 0], pos[:-1, 0])[0, 1]) < 0.06
    # The hose moves with the drogue, so the drogue's axis is seen undisturbed.
    assert np.allclose(np.array(d_points), pos[:, None, :], atol=1e-9)


def test_a_step_gives_the_same_measurement_twice_and_across_instances() -> None:
    params = SensingParams(preset=SensingPreset.POOR)
    a, b = (RelativeNavigation(params, PERIOD_S, seed=3) for _ in range(2))
    other = RelativeNavigation(params, PERIOD_S, seed=4)
    for k in range(12):
        first = a.measure(_truth(k), k)
        again = a.measure(_truth(k), k)
        fresh = b.measure(_truth(k), k)
        assert first is not None and again is not None and fresh is not None
        assert np.array_equal(first.pos_ned_m, again.pos_ned_m)
        assert np.array_equal(first.pos_ned_m, fresh.pos_ned_m)
    seen = other.measure(_truth(11), 11)
    assert seen is not None and not np.array_equal(seen.pos_ned_m, fresh.pos_ned_m)


def test_latency_rests_on_the_state_of_delay_steps_ago() -> None:
    nav = RelativeNavigation(SensingParams(position_noise_m=0.0, velocity_noise_mps=0.0,
                                           latency_s=0.061), PERIOD_S, seed=0)
    assert nav.delay_steps == 3 and not nav.is_truth
    seen_steps = []
    for k in range(8):
        measured = nav.measure(_truth(k), k)
        assert measured is not None
        seen_steps.append(round(measured.t_s / PERIOD_S))
    # Before three states are seen, the oldest stands in.
    assert seen_steps == [0, 0, 0, 0, 1, 2, 3, 4]


def test_a_missing_truth_is_missing_while_the_measurement_rests_on_it() -> None:
    nav = RelativeNavigation(SensingParams(latency_s=0.04), PERIOD_S, seed=0)
    assert nav.measure(_truth(0), 0) is not None
    # Two steps of delay: steps 1 and 2 rest on step 0, step 3 on the missing step 1.
    assert nav.measure(None, 1) is not None
    assert nav.measure(_truth(2), 2) is not None
    assert nav.measure(_truth(3), 3) is None
    assert nav.measure(_truth(4), 4) is not None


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
