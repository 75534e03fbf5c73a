"""Observation, docking gate, corridor and collision envelope of the SAC environment, on
hand-built states."""

from __future__ import annotations

import math

import numpy as np
import pytest
from refuel_core.frames import tanker_to_ned
from refuel_core.records import AircraftState, DrogueState
from refuel_core.tanker import TankerTrack
from refuel_core.wind.wake import BurnhamHallockWake, WakeParams
from refuel_sac_node.geometry import (
    Outcome,
    envelope_check,
    gate_status,
    in_corridor,
    observation,
    relative_state,
    wrap_angle_rad,
)

from refuel_sac_node.config import CorridorParams, EnvelopeParams, GateParams, ObservationScales

TRACK = math.radians(30.0)
TANKER = TankerTrack(track_rad=TRACK)


def _receiver(
    probe_ned: np.ndarray, vel_ned: np.ndarray, euler: tuple[float, float, float]
) -> AircraftState:
    z3 = np.zeros(3)
    return AircraftState(
        t_s=0.0,
        pos_ned_m=probe_ned - np.array([4.0, 0.0, 0.0]),
        vel_ned_mps=vel_ned,
        vel_body_mps=z3,
        euler_rad=np.array(euler),
        rates_body_radps=z3,
        airspeed_mps=120.0,
        alpha_rad=0.0,
        beta_rad=0.0,
        surfaces_rad=z3,
        throttle=0.3,
        wind_ned_mps=z3,
        probe_tip_ned_m=probe_ned,
    )


def _drogue(pos: np.ndarray, hose: np.ndarray | None = None) -> DrogueState:
    return DrogueState(
        t_s=0.0,
        pos_ned_m=pos,
        vel_ned_mps=TANKER.velocity_ned_mps,
        hose_points_ned_m=hose if hose is not None else np.zeros((0, 3)),
    )


def test_relative_state_is_in_the_tanker_frame() -> None:
    drogue_pos = np.array([100.0, 50.0, -6000.0])
    rel_tanker = np.array([-30.0, 2.0, -5.0])  # behind, left, below
    probe = drogue_pos + tanker_to_ned(rel_tanker, TRACK)
    vel = TANKER.velocity_ned_mps + tanker_to_ned(np.array([3.0, -1.0, 0.5]), TRACK)
    s = relative_state(_receiver(probe, vel, (0.1, 0.05, TRACK + 0.2)), _drogue(drogue_pos), TRACK)
    np.testing.assert_allclose(s[:3], rel_tanker, atol=1e-9)
    np.testing.assert_allclose(s[3:6], [3.0, -1.0, 0.5], atol=1e-9)
    np.testing.assert_allclose(s[6:], [0.1, 0.05, 0.2], atol=1e-12)


def test_heading_is_wrapped() -> None:
    assert wrap_angle_rad(2 * math.pi + 0.1) == pytest.approx(0.1)
    assert wrap_angle_rad(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle_rad(3 * math.pi / 2) == pytest.approx(-math.pi / 2)


def test_observation_divides_by_the_scales_and_clips() -> None:
    scales = ObservationScales(
        position_x_m=50.0,
        position_y_m=10.0,
        position_z_m=10.0,
        velocity_mps=5.0,
        bank_rad=0.5,
        pitch_rad=0.2,
        heading_rad=0.2,
        clip=5.0,
    )
    drogue_pos = np.array([0.0, 0.0, -6000.0])
    probe = drogue_pos + tanker_to_ned(np.array([-25.0, 100.0, -4.0]), TRACK)
    obs = observation(
        _receiver(probe, TANKER.velocity_ned_mps, (0.25, 0.1, TRACK - 0.1)),
        _drogue(drogue_pos),
        TRACK,
        scales,
        previous_velocity_mps=(2.5, -50.0, 1.0),
    )
    assert obs.dtype == np.float32
    np.testing.assert_allclose(
        obs,
        [-0.5, 5.0, -0.4, 0, 0, 0, 0.5, 0.5, -0.5, 0, 0, 0, 0.5, -5.0, 0.2],
        atol=1e-6,
    )


GATE = GateParams(
    range_m=10.0,
    lateral_tol_m=2.0,
    vertical_tol_m=1.5,
    heading_tol_rad=0.1,
    closure_min_mps=0.0,
    closure_max_mps=4.0,
    overrun_range_m=4.0,
)


def _state(dx: float, dy: float, dz: float, du: float = 2.0, psi: float = 0.0) -> np.ndarray:
    return np.array([dx, dy, dz, du, 0.0, 0.0, 0.0, 0.0, psi])


def test_gate_success() -> None:
    assert gate_status(_state(-9.0, 1.0, -1.0), GATE) is Outcome.GATE
    assert gate_status(_state(-5.0, -1.9, 1.4, du=3.9, psi=-0.09), GATE) is Outcome.GATE
    assert gate_status(_state(-12.0, 0.0, 0.0), GATE) is Outcome.RUNNING  # not there yet


@pytest.mark.parametrize(
    ("dy", "dz", "du", "psi"),
    [
        (2.5, 0.0, 2.0, 0.0),
        (0.0, -1.6, 2.0, 0.0),
        (0.0, 0.0, 2.0, 0.12),
        (0.0, 0.0, 4.5, 0.0),
        (0.0, 0.0, -0.5, 0.0),
    ],
)
def test_misaligned_inside_the_gate_may_align_until_the_overrun_range(
    dy: float, dz: float, du: float, psi: float
) -> None:
    # Each case breaks one tolerance (lateral, vertical, heading, too fast, opening).
    assert gate_status(_state(-8.5, dy, dz, du, psi), GATE) is Outcome.RUNNING
    assert gate_status(_state(-3.0, dy, dz, du, psi), GATE) is Outcome.GATE_MISS


def test_passing_the_drogue_plane_is_a_miss() -> None:
    assert gate_status(_state(3.0, 0.0, 0.0), GATE) is Outcome.GATE_MISS
    assert gate_status(_state(0.5, 6.0, 6.0), GATE) is Outcome.GATE_MISS


def test_corridor_box() -> None:
    c = CorridorParams(
        behind_max_m=100.0, ahead_max_m=0.0, half_width_m=15.0, below_max_m=35.0, above_max_m=5.0
    )
    assert in_corridor(_state(-50.0, 14.9, -34.9), c)
    assert not in_corridor(_state(-50.0, 15.1, 0.0), c)
    assert not in_corridor(_state(-50.0, 0.0, 5.1), c)
    assert not in_corridor(_state(-50.0, 0.0, -35.1), c)
    assert not in_corridor(_state(-100.1, 0.0, 0.0), c)
    assert not in_corridor(_state(0.1, 0.0, 0.0), c)


ENVELOPE = EnvelopeParams()


def test_vortex_core_envelope_around_the_wake_cores() -> None:
    wake = BurnhamHallockWake(TANKER, WakeParams())
    far_drogue = _drogue(TANKER.point_ned_m([-40.0, 0.0, -12.0], 0.0))
    core = wake.vortex_centres_ned_m(np.array([60.0]), 0.0)[0, 0]
    radial = tanker_to_ned(np.array([0.0, 0.0, 1.0]), TRACK)  # straight up from the core
    r = ENVELOPE.vortex_radius_m
    inside = envelope_check(core + (r - 0.2) * radial, 0.0, far_drogue, TANKER, wake, ENVELOPE)
    outside = envelope_check(core + (r + 0.2) * radial, 0.0, far_drogue, TANKER, wake, ENVELOPE)
    assert inside.outcome is Outcome.VORTEX_CORE
    assert inside.vortex_clearance_m == pytest.approx(-0.2, abs=1e-6)
    assert outside.outcome is Outcome.RUNNING
    assert outside.vortex_clearance_m == pytest.approx(0.2, abs=1e-6)


def test_hose_and_tanker_envelopes() -> None:
    attach = TANKER.point_ned_m([-20.0, 0.0, -3.0], 0.0)
    drogue_pos = TANKER.point_ned_m([-40.0, 0.0, -11.0], 0.0)
    hose = np.linspace(attach, drogue_pos, 11)
    d = _drogue(drogue_pos, hose)
    mid = 0.2 * attach + 0.8 * drogue_pos
    # A point 1 m to the side of the hose, near the drogue: inside the hose clearance only.
    side = tanker_to_ned(np.array([0.0, 1.0, 0.0]), TRACK)
    check = envelope_check(mid + side, 0.0, d, TANKER, None, ENVELOPE)
    assert check.outcome is Outcome.HOSE
    assert check.hose_clearance_m == pytest.approx(1.0 - ENVELOPE.hose_clearance_m, abs=1e-6)
    # Right under the tanker's fuselage, 2 m below its axis.
    body = envelope_check(
        TANKER.point_ned_m([10.0, 0.0, -2.0], 0.0), 0.0, d, TANKER, None, ENVELOPE
    )
    assert body.outcome is Outcome.TANKER_BODY
    # Far behind and below everything: clear.
    clear = envelope_check(
        TANKER.point_ned_m([-90.0, 0.0, -20.0], 0.0), 0.0, d, TANKER, None, ENVELOPE
    )
    assert (
        clear.outcome is Outcome.RUNNING
        and clear.tanker_clearance_m > 0
        and clear.hose_clearance_m > 0
    )
