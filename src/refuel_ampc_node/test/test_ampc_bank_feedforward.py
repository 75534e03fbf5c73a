"""Reference shaping of the AMPC's body outputs (``bank_feedforward``, ``sideslip_reference``).

* The bank reference is the coordinated-turn bank atan(-a_left / g) of the predicted drogue's
  lateral acceleration (checked against the analytic acceleration of a sinusoid), bounded by
  ``bank_feedforward_limit_rad``, zero when switched off.
* The sideslip reference puts the measured wind's body-y component on the dv output.
* Closed loop, NumPy receiver in calm air, a target swinging 1 m laterally at the drogue's
  0.22 Hz (closure held back): the feedforward cuts the lateral tracking RMS to less than half.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.params import AmpcParams, load_ampc_params
from refuel_core.constants import G0_MPS2
from refuel_core.frames import ned_to_tanker
from refuel_core.records import DrogueState
from refuel_sim_node.jsbsim_plant import PlantParams
from refuel_sim_node.numpy_plant import NumpyPlant

#: The drogue's lateral swing in the paper scenario (refuel_ampc_node README) [Hz].
SWING_HZ = 0.22
SWING_AMPLITUDE_M = 1.0
#: Tracking is scored after the start transient [s] up to the end of the run [s].
SCORE_FROM_S = 10.0
RUN_S = 30.0


def test_bank_reference_is_the_coordinated_turn_bank() -> None:
    ctrl = AmpcController(AmpcParams(bank_feedforward=True))
    dt = ctrl.params.dt_s
    omega = 2.0 * math.pi * SWING_HZ
    t = dt * np.arange(0, ctrl.params.np_steps + 1)
    y = SWING_AMPLITUDE_M * np.sin(omega * t)
    pos = np.zeros((ctrl.params.np_steps, 3))
    pos[:, 1] = y[1:]
    bank = ctrl._coordinated_bank_rad(np.array([0.0, y[0], 0.0]), pos)
    a_left = -SWING_AMPLITUDE_M * omega**2 * np.sin(omega * t[1:])
    expected = np.arctan(-a_left / G0_MPS2)
    # Central second differences: error (omega dt)^2 / 12 relative, plus the repeated last row.
    np.testing.assert_allclose(bank[:-1], expected[:-1], atol=2e-3)
    # Drogue accelerating to the right (-Y): bank right (positive roll in FRD).
    i = int(np.argmin(a_left[:-1]))
    assert a_left[i] < 0.0 and bank[i] > 0.0


def test_bank_reference_is_bounded_and_off_by_default() -> None:
    limit = 0.2
    ctrl = AmpcController(AmpcParams(bank_feedforward=True, bank_feedforward_limit_rad=limit))
    pos = np.zeros((ctrl.params.np_steps, 3))
    pos[:, 1] = 50.0 * (np.arange(ctrl.params.np_steps) % 2)  # violent zig-zag
    bank = ctrl._coordinated_bank_rad(np.zeros(3), pos)
    assert np.max(np.abs(bank)) == pytest.approx(limit)
    off = AmpcController(AmpcParams())
    assert off._bank_output is not None
    _reset(off)
    y_ref = off._reference(0.0, np.zeros(3), np.zeros(3))
    assert np.all(y_ref[:, off._bank_output] == 0.0)


def test_sideslip_reference_uses_the_wind_body_component() -> None:
    ctrl = AmpcController(AmpcParams(sideslip_reference=True))
    assert ctrl._dv_output is not None
    _reset(ctrl)
    wind_body = np.array([1.0, -2.5, 0.3])
    y_ref = ctrl._reference(0.0, np.zeros(3), np.zeros(3), wind_body)
    assert np.all(y_ref[:, ctrl._dv_output] == -2.5)
    assert np.all(ctrl._reference(0.0, np.zeros(3), np.zeros(3))[:, ctrl._dv_output] == 0.0)


def _reset(ctrl: AmpcController) -> None:
    """Reset ``ctrl`` at the NumPy receiver's trim with a target 10 m ahead."""
    state = NumpyPlant(params=PlantParams(control_period_s=0.02)).state
    ahead = state.probe_tip_ned_m + np.array([10.0, 0.0, 0.0])
    ctrl.reset(state, DrogueState(state.t_s, ahead, ctrl.model.operating_point.v_nom_ned_mps))


def _lateral_tracking_rms(feedforward: bool) -> float:
    """Lateral RMS [m] of tip minus target, NumPy receiver, calm air, closure held back."""
    params = load_ampc_params(overrides=(
        f"bank_feedforward:={'true' if feedforward else 'false'}",
        # The setting the feedforward was measured in (package README): the paper's single
        # linearisation per cycle, the fixed increment-AR predictor and the second
        # configuration's weights (the shipped, higher ones need the successive linearisation).
        "ltv_points:=0", "drogue_predictor:=increment_ar",
        "q_position:=[4.0, 32.0, 32.0]", "q_velocity:=[0.5, 0.5, 0.5]",
        "r_increment:=[50.0, 15.0, 50.0, 5.0]", "throttle_rate_limit_per_s:=2.0",
        # The gate never opens (radius below any error reached): pure tracking behind the target.
        "closure_gate_radius_m:=0.01", "closure_gate_window_m:=[6.0, 5.0]",
    ))
    controller = AmpcController(params)
    plant = NumpyPlant(params=PlantParams(control_period_s=0.02))
    state = plant.state
    v_nom = controller.model.operating_point.v_nom_ned_mps
    start = state.probe_tip_ned_m + np.array([10.0, 0.0, 0.0])
    omega = 2.0 * math.pi * SWING_HZ

    def target(t: float) -> DrogueState:
        east = SWING_AMPLITUDE_M * math.sin(omega * t)
        east_rate = SWING_AMPLITUDE_M * omega * math.cos(omega * t)
        return DrogueState(t_s=t, pos_ned_m=start + v_nom * t + np.array([0.0, east, 0.0]),
                           vel_ned_mps=v_nom + np.array([0.0, east_rate, 0.0]))

    drogue = target(0.0)
    controller.reset(state, drogue)
    errors = []
    while state.t_s < RUN_S:
        out = controller.step(state, drogue)
        state = plant.step(out.command)
        drogue = target(state.t_s)
        if state.t_s >= SCORE_FROM_S:
            errors.append(ned_to_tanker(state.probe_tip_ned_m - drogue.pos_ned_m, 0.0)[1])
    return float(np.sqrt(np.mean(np.square(errors))))


def test_feedforward_halves_the_lateral_tracking_error_of_a_swinging_target() -> None:
    without = _lateral_tracking_rms(False)
    with_ff = _lateral_tracking_rms(True)
    assert with_ff < 0.5 * without, (with_ff, without)
