"""Mission picture helpers: mode spans from per-step decisions, vortex cores in the tanker frame
against the wake model's formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest
from refuel_core.records import Mode
from refuel_core.tanker import TankerTrack
from refuel_core.wind.wake import BurnhamHallockWake, WakeParams
from refuel_evaluation.mission_picture import ModeSpan, mode_spans, wake_cores_tanker_m


def test_mode_spans_collapse_repeats_and_end_at_the_next_change() -> None:
    decisions = [(0.0, Mode.RENDEZVOUS, ""), (0.02, Mode.RENDEZVOUS, ""),
                 (15.0, Mode.DOCKING, "handover"), (15.02, Mode.DOCKING, ""),
                 (25.0, Mode.BREAKAWAY, "probe_past_drogue_plane")]
    assert mode_spans(decisions, 27.0) == (
        ModeSpan(Mode.RENDEZVOUS, 0.0, 15.0, ""),
        ModeSpan(Mode.DOCKING, 15.0, 25.0, "handover"),
        ModeSpan(Mode.BREAKAWAY, 25.0, 27.0, "probe_past_drogue_plane"),
    )
    assert mode_spans([], 1.0) == ()


@pytest.mark.parametrize("track_rad", [0.0, 0.4, -2.0])
def test_wake_cores_are_b0_apart_and_sink_at_w0_over_v(track_rad: float) -> None:
    tanker = TankerTrack(track_rad=track_rad)
    params = WakeParams()
    cores = wake_cores_tanker_m(BurnhamHallockWake(tanker, params), tanker, 60.0, samples=7)
    assert cores.shape == (7, 2, 3)
    # Port (left, +Y) first, b0 = (pi/4) b apart, in every station; the frame turns with the
    # track so the numbers do not depend on it.
    assert np.allclose(cores[:, 0, 1] - cores[:, 1, 1], params.core_spacing_m)
    behind = params.wing_offset_fwd_m - cores[:, 0, 0]
    assert np.allclose(behind, np.linspace(0.0, 60.0, 7))
    sink = params.descent_rate_mps / tanker.airspeed_mps
    assert np.allclose(cores[:, 0, 2], params.wing_offset_up_m - sink * behind)
    with pytest.raises(ValueError):
        wake_cores_tanker_m(BurnhamHallockWake(tanker, params), tanker, math.nan)


def test_tanker_track_is_extrapolated_where_odometry_is_missing() -> None:
    from refuel_evaluation.mission_picture import _interpolate_track

    v = np.array([120.0, 5.0, 0.0])
    known_t = np.arange(0.5, 2.0, 0.02)
    known = known_t[:, None] * v
    t = np.arange(0.0, 3.0, 0.02)
    assert np.allclose(_interpolate_track(t, known_t, known), t[:, None] * v)
