"""The transient crosswind as a scenario option: its shape against the 1-cosine formula, its
direction in the tanker frame, validation naming the field, and one shared field for the
receiver and the hose-drogue."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from refuel_core.frames import ned_to_tanker
from refuel_core.params import ParameterError, build
from refuel_core.scenario import ScenarioParams
from refuel_core.scenarios import load_scenario
from refuel_core.tanker import TankerTrack
from refuel_core.wind import WindSource
from refuel_core.wind.crosswind import CrosswindParams, TransientCrosswind
from refuel_core.wind.dryden import DrydenTurbulence
from refuel_core.wind.field import WindFieldParams, build_wind_field
from refuel_core.wind.wake import BurnhamHallockWake


def one_minus_cosine(t: np.ndarray, t0: float, peak: float, rise: float,
                     duration: float) -> np.ndarray:
    """The gust written out piecewise (rise, hold, decay) for the check."""
    tau = t - t0
    out = np.zeros_like(t)
    rising = (tau >= 0.0) & (tau < rise)
    out[rising] = 0.5 * peak * (1.0 - np.cos(np.pi * tau[rising] / rise))
    out[(tau >= rise) & (tau <= duration - rise)] = peak
    falling = (tau > duration - rise) & (tau <= duration)
    out[falling] = 0.5 * peak * (1.0 - np.cos(np.pi * (duration - tau[falling]) / rise))
    return out


def test_gust_follows_the_one_minus_cosine_shape_with_a_hold() -> None:
    p = CrosswindParams(enabled=True, onset_s=12.0, peak_mps=6.0, rise_s=1.0, duration_s=4.0)
    gust = TransientCrosswind(p, 0.0)
    t = np.linspace(0.0, 20.0, 2001)
    speed = np.array([gust.speed_mps(float(x)) for x in t])
    np.testing.assert_allclose(speed, one_minus_cosine(t, 12.0, 6.0, 1.0, 4.0), atol=1e-12)
    assert gust.speed_mps(11.999) == 0.0 and gust.speed_mps(16.001) == 0.0
    assert gust.speed_mps(12.5) == pytest.approx(3.0)  # half the peak at mid-rise
    # Each 1-cosine flank carries half of peak x rise: integral A (T - T_r).
    integral = float(np.sum(speed) * (t[1] - t[0]))
    assert integral == pytest.approx(6.0 * (4.0 - 1.0), rel=2e-3)


def test_pure_gust_peaks_at_mid_duration() -> None:
    gust = TransientCrosswind(CrosswindParams(enabled=True, rise_s=1.5, duration_s=3.0), 0.0)
    assert gust.speed_mps(13.5) == pytest.approx(gust.params.peak_mps)
    assert gust.speed_mps(12.75) == pytest.approx(0.5 * gust.params.peak_mps)


@pytest.mark.parametrize("track_rad", [0.0, 0.5 * math.pi, -2.0])
def test_direction_is_fixed_in_the_tanker_frame(track_rad: float) -> None:
    p = CrosswindParams(enabled=True, onset_s=0.0, peak_mps=5.0, rise_s=0.5, duration_s=3.0,
                        direction_tanker_rad=0.5 * math.pi)
    gust = TransientCrosswind(p, track_rad)
    assert isinstance(gust, WindSource)
    pts = np.random.default_rng(3).normal(0.0, 50.0, (4, 3))
    v = gust.velocity_ned_mps(pts, 1.0)  # in the hold
    np.testing.assert_allclose(v, np.tile(v[0], (4, 1)))  # uniform in space
    np.testing.assert_allclose(ned_to_tanker(v[0], track_rad), [0.0, 5.0, 0.0], atol=1e-12)
    if track_rad == 0.5 * math.pi:
        # Flying east, the tanker's left is north.
        np.testing.assert_allclose(v[0], [5.0, 0.0, 0.0], atol=1e-12)


def test_headwind_direction_and_disabled_gust() -> None:
    head = TransientCrosswind(CrosswindParams(enabled=True, onset_s=0.0, rise_s=0.5,
                                              duration_s=2.0, direction_tanker_rad=math.pi), 0.0)
    # Flying north, a gust towards the tanker's rear blows south.
    np.testing.assert_allclose(head.velocity_ned_mps(np.zeros(3), 1.0)[0],
                               [-head.params.peak_mps, 0.0, 0.0], atol=1e-12)
    off = TransientCrosswind(CrosswindParams(enabled=False), 0.0)
    assert np.all(off.velocity_ned_mps(np.zeros((2, 3)), 13.0) == 0.0)
    with pytest.raises(ValueError, match="not finite"):
        off.velocity_ned_mps(np.array([[0.0, math.nan, 0.0]]), 13.0)


def test_bad_parameters_name_the_field() -> None:
    with pytest.raises(ParameterError, match="duration_s"):
        build(CrosswindParams, {"rise_s": 2.0, "duration_s": 3.0})
    with pytest.raises(ParameterError, match="peak_mps"):
        build(CrosswindParams, {"peak_mps": -1.0})
    with pytest.raises(ParameterError, match="rise_s"):
        build(CrosswindParams, {"rise_s": 0.0})
    with pytest.raises(ParameterError, match="crosswind"):
        WindFieldParams(crosswind="strong")  # type: ignore[arg-type]


def test_field_adds_the_crosswind_only_when_enabled() -> None:
    tanker = TankerTrack()
    off = build_wind_field(WindFieldParams(), tanker)
    assert off.find_source(TransientCrosswind) is None
    gust_params = CrosswindParams(enabled=True, onset_s=1.0)
    on = build_wind_field(WindFieldParams(crosswind=gust_params), tanker)
    assert isinstance(on.find_source(BurnhamHallockWake), BurnhamHallockWake)
    assert isinstance(on.find_source(DrydenTurbulence), DrydenTurbulence)
    gust = on.find_source(TransientCrosswind)
    assert gust is not None
    pts = tanker.point_ned_m([-20.0, 0.0, -3.0], 2.5) + np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 0.5]])
    t_peak = gust_params.onset_s + 0.5 * gust_params.duration_s
    np.testing.assert_allclose(
        on.velocity_ned_mps(pts, t_peak),
        off.velocity_ned_mps(pts, t_peak) + gust.velocity_ned_mps(pts, t_peak), atol=1e-12)


def test_crosswind_scenario_reaches_the_receiver_and_the_hose() -> None:
    from refuel_drogue_node.drogue_sim import build_hose_drogue
    from refuel_drogue_node.hose_params import HoseDrogueParams
    from refuel_sim_node.receiver_sim import ReceiverSimulation

    scenario = load_scenario("paper_crosswind").with_seed(4)
    assert scenario.wind.crosswind.enabled and scenario.wind.crosswind.onset_s == 12.0
    # The same as the paper's scenario but for the crosswind group and the start.
    paper = load_scenario("paper").with_seed(4)
    assert replace(scenario, name=paper.name, wind=replace(scenario.wind,
                   crosswind=paper.wind.crosswind),
                   docking_start_tanker_m=paper.docking_start_tanker_m) == paper
    hose = build_hose_drogue(scenario, HoseDrogueParams())
    with ReceiverSimulation(scenario) as sim:
        for field in (hose.wind, sim.wind):
            assert field.find_source(TransientCrosswind) is not None  # type: ignore[attr-defined]
        pts = np.zeros((1, 3))
        np.testing.assert_allclose(hose.wind.velocity_ned_mps(pts, 13.5),
                                   sim.wind.velocity_ned_mps(pts, 13.5))


def test_default_scenario_has_no_crosswind() -> None:
    assert not ScenarioParams().wind.crosswind.enabled
    assert not load_scenario("paper").wind.crosswind.enabled
