"""Guidance tracker: gains from the receiver's derivatives; step responses on the JSBSim plant."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from refuel_core.atmosphere import isa
from refuel_core.constants import G0_MPS2
from refuel_core.records import AircraftState
from refuel_sac_node.guidance_tracker import (
    GuidanceCommand,
    GuidanceTracker,
    TrackerParams,
    design_gains,
    receiver_derivatives,
)
from refuel_sim_node.aircraft_params import RECEIVER
from refuel_sim_node.jsbsim_plant import JSBSimPlant, PlantParams

DT_S = 0.02


def test_derivatives_and_pole_placement_follow_the_formulas() -> None:
    d = receiver_derivatives(RECEIVER, 120.0, 6000.0)
    rho = isa(6000.0).density_kgpm3
    qbar = 0.5 * rho * 120.0**2
    g, m, a = RECEIVER.geometry, RECEIVER.mass, RECEIVER.aero
    assert d.l_p_per_s == pytest.approx(
        qbar * g.wing_area_m2 * g.span_m**2 * a.c_roll_p / (240.0 * m.ixx_kgm2)
    )
    assert d.m_de_per_s2 == pytest.approx(
        qbar * g.wing_area_m2 * g.chord_m * a.c_pitch_de / m.iyy_kgm2
    )
    p = TrackerParams()
    k = design_gains(p, d)
    # Closed roll-rate pole: L_p - k_p |L_da| = -w_p.
    assert d.l_p_per_s - k.k_roll_rate * abs(d.l_da_per_s2) == pytest.approx(
        -p.roll_rate_bandwidth_radps
    )
    assert d.m_q_per_s - k.k_pitch_rate * abs(d.m_de_per_s2) == pytest.approx(
        -p.pitch_rate_bandwidth_radps
    )
    assert k.throttle_per_accel == pytest.approx(2500.0 / 8000.0)


def _fly(command: Callable[[float], GuidanceCommand], seconds: float) -> list[AircraftState]:
    with JSBSimPlant(RECEIVER, PlantParams(control_period_s=DT_S)) as plant:
        state = plant.state
        tracker = GuidanceTracker(TrackerParams(), DT_S)
        tracker.reset(state, 0.0)
        states = [state]
        for k in range(int(round(seconds / DT_S))):
            out = tracker.step(command(k * DT_S), state)
            assert out.command.is_finite()
            state = plant.step(out.command)
            states.append(state)
        return states


def test_zero_command_holds_trim() -> None:
    states = _fly(lambda t: GuidanceCommand(0.0, 0.0, 0.0), 20.0)
    h0 = -states[0].pos_ned_m[2]
    assert max(abs(-s.pos_ned_m[2] - h0) for s in states) < 1.0
    assert max(abs(s.euler_rad[0]) for s in states) < math.radians(0.5)
    assert abs(states[-1].vel_ned_mps[0] - states[0].vel_ned_mps[0]) < 0.3


def test_turn_rate_step_gives_the_coordinated_bank() -> None:
    psi_dot = 0.03
    states = _fly(lambda t: GuidanceCommand(psi_dot if t >= 1.0 else 0.0, 0.0, 0.0), 16.0)
    end = states[-1]
    v = end.airspeed_mps
    phi_expected = math.atan(v * psi_dot / G0_MPS2)
    assert end.euler_rad[0] == pytest.approx(phi_expected, abs=math.radians(1.5))
    # Heading rate over the last 4 s within 10 % of the command.
    rate = (states[-1].euler_rad[2] - states[-201].euler_rad[2]) / 4.0
    assert rate == pytest.approx(psi_dot, rel=0.1)
    assert max(abs(s.beta_rad) for s in states) < math.radians(1.0)
    h0 = -states[0].pos_ned_m[2]
    assert max(abs(-s.pos_ned_m[2] - h0) for s in states) < 5.0


def test_pitch_rate_step_raises_the_attitude_by_its_integral() -> None:
    states = _fly(lambda t: GuidanceCommand(0.0, 0.02 if 1.0 <= t < 3.0 else 0.0, 0.0), 20.0)
    dtheta = np.array([s.euler_rad[1] - states[0].euler_rad[1] for s in states])
    # The reference rises by 0.02 rad/s x 2 s; the attitude settles on it (integral action) with
    # a bounded overshoot from the rate loop's lag during the ramp.
    assert dtheta[-1] == pytest.approx(0.04, rel=0.05)
    assert dtheta.max() < 0.04 * 1.3
    assert states[-1].vel_ned_mps[2] < -2.0  # climbing (NED down velocity negative)


def test_acceleration_step_changes_the_ground_speed() -> None:
    states = _fly(lambda t: GuidanceCommand(0.0, 0.0, 0.5 if 1.0 <= t < 5.0 else 0.0), 14.0)
    dv = states[-1].vel_ned_mps[0] - states[0].vel_ned_mps[0]
    assert dv == pytest.approx(2.0, rel=0.25)
    assert np.all(np.isfinite([s.throttle for s in states]))
    assert max(s.throttle for s in states) > states[0].throttle + 0.1
