"""The assembled wind field: parameters, composition, extra (mutable) sources, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from refuel_core.benchmarks_wind import run_benchmarks
from refuel_core.params import ParameterError, load_params
from refuel_core.tanker import TankerTrack
from refuel_core.wind import CalmAir, CompositeWind, FloatArray, validate_points_ned_m
from refuel_core.wind.dryden import DrydenParams, DrydenTurbulence, TurbulencePreset
from refuel_core.wind.field import WindFieldParams, build_wind_field
from refuel_core.wind.wake import BurnhamHallockWake, WakeParams


class SettableUniformWind:
    """A test source whose owner sets a uniform velocity between ticks (like a bow wave)."""

    def __init__(self) -> None:
        self.velocity = np.zeros(3)

    def update(self, velocity_ned_mps: FloatArray) -> None:
        self.velocity = np.asarray(velocity_ned_mps, dtype=float)

    def velocity_ned_mps(self, points_ned_m: FloatArray, t_s: float) -> FloatArray:
        pts = validate_points_ned_m(points_ned_m, t_s)
        return np.broadcast_to(self.velocity, pts.shape)


class BufferReturningWind:
    """A source that hands out its own buffer: the composite must not write into it."""

    def __init__(self) -> None:
        self.buffer = np.ones((4, 3))

    def velocity_ned_mps(self, points_ned_m: FloatArray, t_s: float) -> FloatArray:
        return self.buffer


@pytest.fixture
def tanker() -> TankerTrack:
    return TankerTrack(track_rad=0.3)


def docking_points(tanker: TankerTrack, t_s: float) -> np.ndarray:
    offsets = [(-25.0, 0.0, -3.0), (-35.0, 2.0, -4.0), (-40.0, -15.0, -1.0), (-60.0, 16.0, 0.0)]
    return np.array([tanker.point_ned_m(o, t_s) for o in offsets])


def test_default_field_is_wake_plus_turbulence(tanker: TankerTrack) -> None:
    field = build_wind_field(WindFieldParams(), tanker)
    wake = field.find_source(BurnhamHallockWake)
    turb = field.find_source(DrydenTurbulence)
    assert wake is not None and turb is not None
    assert turb.sigmas_mps == (3.0, 3.0, 3.0)
    pts = docking_points(tanker, 5.0)
    total = field.velocity_ned_mps(pts, 5.0)
    np.testing.assert_allclose(
        total, wake.velocity_ned_mps(pts, 5.0) + turb.velocity_ned_mps(pts, 5.0), atol=1e-12
    )
    # A second build from the same parameters is the same air (the plant and the drogue each
    # build their own).
    np.testing.assert_array_equal(
        build_wind_field(WindFieldParams(), tanker).velocity_ned_mps(pts, 5.0), total
    )


def test_switches_and_calm(tanker: TankerTrack) -> None:
    no_wake = build_wind_field(WindFieldParams(wake_enabled=False), tanker)
    assert no_wake.find_source(BurnhamHallockWake) is None
    calm_turb = WindFieldParams(turbulence=DrydenParams(preset=TurbulencePreset.CALM))
    assert build_wind_field(calm_turb, tanker).find_source(DrydenTurbulence) is None
    nothing = build_wind_field(
        WindFieldParams(wake_enabled=False, turbulence_enabled=False), tanker
    )
    assert nothing.sources == ()
    np.testing.assert_array_equal(nothing.velocity_ned_mps(docking_points(tanker, 0.0), 0.0), 0.0)


def test_params_from_nested_overrides() -> None:
    p = load_params(
        WindFieldParams,
        "sim_node",
        overrides=[
            "wake_enabled:=false",
            "wake.circulation_m2ps:=300",
            "turbulence.preset:=severe",
            "turbulence.seed:=9",
        ],
    )
    assert not p.wake_enabled and p.wake.circulation_m2ps == 300.0
    assert p.turbulence.preset is TurbulencePreset.SEVERE and p.turbulence.seed == 9
    with pytest.raises(ParameterError, match="turbulence.grid_spacing_m"):
        load_params(WindFieldParams, "sim_node", overrides=["turbulence.grid_spacing_m:=0"])
    with pytest.raises(ParameterError, match="wake.core_radius_m"):
        load_params(WindFieldParams, "sim_node", overrides=["wake.core_radius_m:=-1"])
    with pytest.raises(ParameterError, match="wake"):
        WindFieldParams(wake=DrydenParams())  # type: ignore[arg-type]


def test_extra_mutable_source_is_seen_after_update(tanker: TankerTrack) -> None:
    base = build_wind_field(WindFieldParams(), tanker)
    bow = SettableUniformWind()
    field = base.with_sources(bow)
    same = build_wind_field(WindFieldParams(), tanker, extra_sources=[bow])
    pts = docking_points(tanker, 2.0)
    before = field.velocity_ned_mps(pts, 2.0)
    np.testing.assert_allclose(before, base.velocity_ned_mps(pts, 2.0))
    bow.update(np.array([0.5, -0.25, 0.1]))
    after = field.velocity_ned_mps(pts, 2.0)
    np.testing.assert_allclose(after - before, np.tile([0.5, -0.25, 0.1], (4, 1)), atol=1e-12)
    np.testing.assert_allclose(same.velocity_ned_mps(pts, 2.0), after, atol=1e-12)
    # with_sources left the original composite alone.
    assert len(base.sources) == 2 and field.sources[-1] is bow


def test_composite_does_not_write_into_a_source_buffer(tanker: TankerTrack) -> None:
    src = BufferReturningWind()
    field = CompositeWind([src, CalmAir(), SettableUniformWind()]).with_sources(src)
    out = field.velocity_ned_mps(np.zeros((4, 3)), 0.0)
    np.testing.assert_array_equal(out, 2.0)
    np.testing.assert_array_equal(src.buffer, 1.0)
    with pytest.raises(TypeError, match="WindSource"):
        CompositeWind([object()])  # type: ignore[list-item]


def test_composite_rejects_bad_points(tanker: TankerTrack) -> None:
    field = build_wind_field(WindFieldParams(), tanker)
    with pytest.raises(ValueError, match="point 1 is not finite"):
        field.velocity_ned_mps(np.array([[0.0, 0.0, -6000.0], [math.nan, 0.0, -6000.0]]), 0.0)
    with pytest.raises(ValueError, match="shape"):
        field.velocity_ned_mps(np.zeros((3, 4)), 0.0)
    with pytest.raises(ValueError, match="t_s"):
        field.velocity_ned_mps(np.zeros((1, 3)), math.nan)
    assert field.velocity_ned_mps(np.array([0.0, 0.0, -6000.0]), 0.0).shape == (1, 3)


def test_wake_params_reach_the_source(tanker: TankerTrack) -> None:
    field = build_wind_field(WindFieldParams(wake=WakeParams(tanker_span_m=30.0)), tanker)
    wake = field.find_source(BurnhamHallockWake)
    assert wake is not None
    assert wake.core_spacing_m == pytest.approx(math.pi / 4 * 30.0)


def test_benchmarks_quick_returns_finite_metrics() -> None:
    metrics = run_benchmarks(quick=True)
    for key in ("wind_eval_us_25pts", "wind_eval_us_10pts", "wake_eval_us_25pts"):
        assert key in metrics
    assert all(math.isfinite(v) and v > 0.0 for v in metrics.values())
