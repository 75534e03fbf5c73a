"""Tanker wake: Burnham-Hallock vortex pair against hand-computed numbers (paper §2.1, DESIGN §3).

Geometry used throughout: tanker flying north (track 0) at 120 m/s and 6000 m, so the tanker frame
(X forward, Y left, Z up) is (north, west, up): NED east = -Y, NED down = -Z. The default pair:
Gamma0 = 450 m^2/s, rc = 1.5 m, b0 = pi/4 * 40 m = 31.4159 m, sink w0 = 450 / (2 pi b0).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from refuel_core.params import ParameterError, load_params
from refuel_core.tanker import TankerTrack
from refuel_core.wind import CompositeWind, WindSource
from refuel_core.wind.wake import (
    PORT,
    STARBOARD,
    BurnhamHallockWake,
    WakeParams,
    burnham_hallock_tangential_velocity_mps,
    wake_onset_factor,
)

GAMMA = 450.0
RC = 1.5
B0 = math.pi / 4.0 * 40.0
HALF = B0 / 2.0
V = 120.0
ALT = 6000.0
W0 = GAMMA / (2.0 * math.pi * B0)


def vt(r: float) -> float:
    """Burnham-Hallock V_theta(r) written out as in the paper."""
    return GAMMA / (2.0 * math.pi * r) * r * r / (r * r + RC * RC)


@pytest.fixture
def north_wake() -> BurnhamHallockWake:
    return BurnhamHallockWake(TankerTrack(airspeed_mps=V, altitude_m=ALT, track_rad=0.0))


def station_point(
    d_behind: float, y_left: float, z_up_rel_core: float, t_s: float = 0.0
) -> np.ndarray:
    """NED point d behind the wing (track north), y to the left, z above the local core height."""
    core_up = -W0 * d_behind / V
    north = V * t_s - d_behind
    return np.array([north, -y_left, -(ALT + core_up + z_up_rel_core)])


def test_tangential_velocity_hand_values() -> None:
    r = np.array([0.0, 0.75, 1.5, 3.0, 10.0, 100.0])
    got = burnham_hallock_tangential_velocity_mps(r, GAMMA, RC)
    # By hand: Gamma/(2 pi r) * r^2/(r^2 + rc^2).
    expected = [
        0.0,
        450.0 / (2 * math.pi * 0.75) * 0.5625 / (0.5625 + 2.25),  # 19.099
        450.0 / (2 * math.pi * 1.5) * 2.25 / 4.5,  # 23.873 = Gamma / (4 pi rc)
        450.0 / (2 * math.pi * 3.0) * 9.0 / 11.25,  # 19.099
        450.0 / (2 * math.pi * 10.0) * 100.0 / 102.25,  # 7.004
        450.0 / (2 * math.pi * 100.0) * 10000.0 / 10002.25,  # ~ potential vortex 0.7162
    ]
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    assert got[2] == pytest.approx(23.8732, abs=1e-4)
    assert got[3] == pytest.approx(19.0986, abs=1e-4)


def test_tangential_velocity_peaks_at_core_radius() -> None:
    r = np.linspace(0.0, 20.0, 200_001)
    v = burnham_hallock_tangential_velocity_mps(r, GAMMA, RC)
    assert r[int(np.argmax(v))] == pytest.approx(RC, abs=1e-4)
    assert v.max() == pytest.approx(GAMMA / (4 * math.pi * RC), rel=1e-9)
    # Rising inside the core, falling outside.
    assert np.all(np.diff(v[r < RC]) > 0) and np.all(np.diff(v[r > RC]) < 0)


def test_tangential_velocity_rejects_bad_radius() -> None:
    with pytest.raises(ValueError):
        burnham_hallock_tangential_velocity_mps([-1.0])
    with pytest.raises(ValueError):
        burnham_hallock_tangential_velocity_mps([math.nan])


def test_params_derived_and_validated() -> None:
    p = WakeParams()
    assert p.core_spacing_m == pytest.approx(31.4159, abs=1e-4)
    assert p.descent_rate_mps == pytest.approx(450.0 / (2 * math.pi * 31.41592653589793), rel=1e-12)
    assert p.descent_rate_mps == pytest.approx(2.2797, abs=1e-4)
    assert WakeParams(descent_enabled=False).descent_rate_mps == 0.0
    with pytest.raises(ParameterError, match="core_radius_m"):
        WakeParams(core_radius_m=0.0)
    with pytest.raises(ParameterError, match="circulation_m2ps"):
        WakeParams(circulation_m2ps=math.inf)
    with pytest.raises(ParameterError, match="spacing_ratio"):
        load_params(WakeParams, "n", overrides=["spacing_ratio:=1.5"])
    loaded = load_params(WakeParams, "n", overrides=["circulation_m2ps:=300", "onset_length_m:=20"])
    assert loaded.circulation_m2ps == 300.0 and loaded.onset_length_m == 20.0


def test_is_a_wind_source(north_wake: BurnhamHallockWake) -> None:
    assert isinstance(north_wake, WindSource)


def test_downwash_between_cores_hand_value(north_wake: BurnhamHallockWake) -> None:
    # Midway between the cores, at core height, 60 m behind (past the 10 m onset): both vortices
    # push down, each with V_theta(b0/2).
    v = north_wake.velocity_ned_mps(station_point(60.0, 0.0, 0.0), 0.0)[0]
    expected_down = 2 * 450.0 / (2 * math.pi * HALF) * HALF**2 / (HALF**2 + 2.25)  # 9.0365 m/s
    assert v[2] == pytest.approx(expected_down, rel=1e-9)
    assert v[2] == pytest.approx(9.0365, abs=1e-3)
    assert v[0] == pytest.approx(0.0, abs=1e-12) and v[1] == pytest.approx(0.0, abs=1e-12)


def test_upwash_outboard_of_each_core(north_wake: BurnhamHallockWake) -> None:
    # 3 m outboard of the port core (left = west): the port vortex gives V_theta(3) up, the
    # starboard one (b0 + 3 m away) V_theta(b0 + 3) down.
    port_out = north_wake.velocity_ned_mps(station_point(60.0, HALF + 3.0, 0.0), 0.0)[0]
    up = vt(3.0) - vt(B0 + 3.0)  # 19.0986 - 2.0771 = 17.0215 m/s
    assert -port_out[2] == pytest.approx(up, rel=1e-9)
    assert -port_out[2] == pytest.approx(17.0215, abs=1e-3)
    stbd_out = north_wake.velocity_ned_mps(station_point(60.0, -HALF - 3.0, 0.0), 0.0)[0]
    assert -stbd_out[2] == pytest.approx(up, rel=1e-9)
    # Just inboard of each core: strong downwash.
    port_in = north_wake.velocity_ned_mps(station_point(60.0, HALF - 1.5, 0.0), 0.0)[0]
    assert port_in[2] == pytest.approx(vt(1.5) + vt(B0 - 1.5), rel=1e-9)


def test_sidewash_above_and_below_the_cores(north_wake: BurnhamHallockWake) -> None:
    # 3 m above the port core the flow goes inboard (to starboard = east); 3 m below, outboard
    # (west). The starboard vortex, at (b0, 3 m) away, adds V_theta(r2) * 3/r2 the other way.
    r2 = math.hypot(B0, 3.0)
    inboard = vt(3.0) - vt(r2) * 3.0 / r2  # 19.0986 - 0.2162 = 18.882 m/s
    above_port = north_wake.velocity_ned_mps(station_point(60.0, HALF, 3.0), 0.0)[0]
    below_port = north_wake.velocity_ned_mps(station_point(60.0, HALF, -3.0), 0.0)[0]
    assert above_port[1] == pytest.approx(inboard, rel=1e-9)  # east = toward starboard
    assert below_port[1] == pytest.approx(-inboard, rel=1e-9)
    assert above_port[1] == pytest.approx(18.882, abs=2e-3)
    above_stbd = north_wake.velocity_ned_mps(station_point(60.0, -HALF, 3.0), 0.0)[0]
    assert above_stbd[1] == pytest.approx(-inboard, rel=1e-9)  # west = toward port = inboard
    # Above/below a core the vertical parts (from the other core) are downwash b0/r2 V(r2).
    assert above_port[2] == pytest.approx(vt(r2) * B0 / r2, rel=1e-9)


def test_descent_of_the_cores(north_wake: BurnhamHallockWake) -> None:
    # 120 m behind = 1 s of wake age: the cores have sunk w0 * 1 s = 2.2797 m.
    centres = north_wake.vortex_centres_ned_m([0.0, 120.0, 240.0], 3.0)
    assert centres.shape == (3, 2, 3)
    wing_north = V * 3.0
    np.testing.assert_allclose(
        centres[:, PORT, 0], [wing_north, wing_north - 120, wing_north - 240]
    )
    np.testing.assert_allclose(centres[:, PORT, 1], -HALF)  # port = left = west
    np.testing.assert_allclose(centres[:, STARBOARD, 1], HALF)
    np.testing.assert_allclose(-centres[:, PORT, 2], [ALT, ALT - W0, ALT - 2 * W0])
    assert W0 == pytest.approx(2.2797, abs=1e-4)
    # The field agrees with the reported centres: at the port core only the starboard core acts,
    # b0 away at the same height, pushing down with V_theta(b0) (which is ~ the sink rate).
    v = north_wake.velocity_ned_mps(centres[1, PORT], 3.0)[0]
    assert v[2] == pytest.approx(vt(B0), rel=1e-9)
    assert v[2] == pytest.approx(2.2745, abs=1e-3)
    assert north_wake.core_distances_m(centres[1], 3.0) == pytest.approx(
        np.array([[0.0, B0], [B0, 0.0]]), abs=1e-9
    )


def test_no_wake_ahead_and_smooth_onset(north_wake: BurnhamHallockWake) -> None:
    ahead = np.array(
        [station_point(-d, y, 0.0) for d in (0.0, 0.5, 5.0, 50.0) for y in (-HALF, 0.0, 3.0)]
    )
    np.testing.assert_array_equal(north_wake.velocity_ned_mps(ahead, 0.0), 0.0)
    # Halfway through the 10 m onset the smoothstep weight is 3/4 - 2/8 = 0.5.
    assert wake_onset_factor(5.0, 10.0) == pytest.approx(0.5)
    assert wake_onset_factor(2.5, 10.0) == pytest.approx(3 * 0.0625 - 2 * 0.015625)
    half = north_wake.velocity_ned_mps(station_point(5.0, 0.0, 0.0), 0.0)[0, 2]
    full = 2 * vt(HALF)
    assert half == pytest.approx(0.5 * full, rel=1e-9)
    # Continuous across the wing station and across the end of the onset.
    for d0 in (0.0, 10.0):
        pair = np.array([station_point(d0 - 1e-6, 0.0, 0.0), station_point(d0 + 1e-6, 0.0, 0.0)])
        v = north_wake.velocity_ned_mps(pair, 0.0)
        assert abs(v[1, 2] - v[0, 2]) < 1e-5


def test_no_axial_component_and_track_rotation() -> None:
    track = math.radians(70.0)
    tanker = TankerTrack(airspeed_mps=V, altitude_m=ALT, track_rad=track)
    wake = BurnhamHallockWake(tanker)
    north = BurnhamHallockWake(TankerTrack(airspeed_mps=V, altitude_m=ALT, track_rad=0.0))
    rng = np.random.default_rng(3)
    offsets = np.column_stack(
        [-rng.uniform(-5, 80, 200), rng.uniform(-30, 30, 200), rng.uniform(-10, 5, 200)]
    )
    t_s = 4.0
    pts = np.array([tanker.point_ned_m(o, t_s) for o in offsets])
    pts_n = np.array([north.tanker.point_ned_m(o, t_s) for o in offsets])
    v = wake.velocity_ned_mps(pts, t_s)
    fwd = np.array([math.cos(track), math.sin(track), 0.0])
    np.testing.assert_allclose(v @ fwd, 0.0, atol=1e-12)
    # Same tanker-frame offsets give the same field, rotated by the track angle.
    v_n = north.velocity_ned_mps(pts_n, t_s)
    rot = np.array(
        [[math.cos(track), -math.sin(track), 0], [math.sin(track), math.cos(track), 0], [0, 0, 1]]
    )
    np.testing.assert_allclose(v, v_n @ rot.T, atol=1e-10)


def test_wake_moves_with_the_tanker(north_wake: BurnhamHallockWake) -> None:
    offsets = [(-30.0, 5.0, -3.0), (-45.0, -HALF, 0.5), (-8.0, 0.0, -1.0)]
    tanker = north_wake.tanker
    at_0 = north_wake.velocity_ned_mps(np.array([tanker.point_ned_m(o, 0.0) for o in offsets]), 0.0)
    at_9 = north_wake.velocity_ned_mps(np.array([tanker.point_ned_m(o, 9.0) for o in offsets]), 9.0)
    np.testing.assert_allclose(at_0, at_9, atol=1e-9)
    # A point fixed in NED sees the tanker fly away: the wake there changes.
    p = tanker.point_ned_m(offsets[0], 0.0)
    assert not np.allclose(north_wake.velocity_ned_mps(p, 0.0), north_wake.velocity_ned_mps(p, 0.5))


def test_wing_offset_shifts_the_cores() -> None:
    tanker = TankerTrack(airspeed_mps=V, altitude_m=ALT)
    wake = BurnhamHallockWake(tanker, WakeParams(wing_offset_up_m=2.0, wing_offset_fwd_m=-4.0))
    c = wake.vortex_centres_ned_m(0.0, 0.0)
    assert c[PORT, 0] == pytest.approx(-4.0) and -c[PORT, 2] == pytest.approx(ALT + 2.0)
    assert wake.distance_behind_wing_m(np.array([[-10.0, 0.0, -ALT]]), 0.0)[0] == pytest.approx(6.0)


def test_bad_points_raise(north_wake: BurnhamHallockWake) -> None:
    with pytest.raises(ValueError, match="not finite"):
        north_wake.velocity_ned_mps(np.array([[0.0, math.nan, -ALT]]), 0.0)
    with pytest.raises(ValueError, match="not finite"):
        north_wake.velocity_ned_mps(np.array([[0.0, 0.0, -ALT], [math.inf, 0.0, 0.0]]), 0.0)
    with pytest.raises(ValueError, match="shape"):
        north_wake.velocity_ned_mps(np.zeros((4, 2)), 0.0)
    with pytest.raises(ValueError, match="t_s"):
        north_wake.velocity_ned_mps(np.zeros((1, 3)), math.nan)
    with pytest.raises(ValueError):
        north_wake.vortex_centres_ned_m([-1.0], 0.0)
    with pytest.raises(ValueError, match="not finite"):
        CompositeWind([north_wake]).velocity_ned_mps(np.array([[0.0, 0.0, math.inf]]), 0.0)


def test_single_point_and_batch_agree(north_wake: BurnhamHallockWake) -> None:
    pts = np.array([station_point(d, y, z) for d, y, z in [(20, 3, 1), (40, -12, -2), (7, 0, 0)]])
    batch = north_wake.velocity_ned_mps(pts, 0.0)
    for i, p in enumerate(pts):
        np.testing.assert_allclose(north_wake.velocity_ned_mps(p, 0.0)[0], batch[i], rtol=1e-12)
