"""The AMPC campaign wrapper on the shared runner: its summary agrees with the shared
montecarlo summary (success, Wilson interval, means) and adds median/p95 miss over the runs that
crossed, the AMPC's counters and the breakaway reasons (synthetic per-run metrics); the judged
closure and the receiver variation on flown paper-scenario seeds."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from refuel_ampc_node.params import load_ampc_params
from refuel_core.constants import CAPTURE_RADIUS_M, CLOSURE_SPEED_MAX_MPS, CLOSURE_SPEED_MIN_MPS
from refuel_core.params import ParameterError
from refuel_core.scenarios import load_scenario
from refuel_evaluation.campaign import RunResult
from refuel_evaluation.campaign import summarise as shared_summarise
from refuel_evaluation.metrics import DockingMetrics, wilson_interval
from refuel_sim_node.aircraft_params import RECEIVER

from experiments.ampc.evaluate_docking import (
    RunRecord,
    breakaway_reasons,
    build_receiver,
    format_summary,
    main,
    run_seed,
    summarise,
    write_outputs,
)


def _metrics(success: bool, miss: float, closure: float, breakaway: str = "") -> DockingMetrics:
    return DockingMetrics(
        success=success, crossed=math.isfinite(miss), miss_distance_m=miss,
        closure_speed_mps=closure, breakaway=bool(breakaway), breakaway_reason=breakaway,
        time_to_dock_s=12.0 if success else math.nan, rmse_x_m=0.5, rmse_y_m=0.4, rmse_z_m=0.3,
        overshoot_y_m=0.1, overshoot_z_m=0.1, pitch_std_deg=1.0, energy_rad2s=0.1,
        saturation_rate=0.0, duration_s=20.0,
    )


def _record(seed: int, metrics: DockingMetrics, fallbacks: int, p99: float,
            wave_offs: int = 0, closure_normal: float = math.nan,
            tilt: float = math.nan) -> RunRecord:
    t = np.linspace(0.0, 1.0, 5)
    return RunRecord(RunResult(seed, "ampc", metrics), 0.2 * (seed + 1), fallbacks, p99, seed,
                     t, np.zeros((5, 3)), wave_offs=wave_offs, closure_normal_mps=closure_normal,
                     plane_tilt_deg=tilt)


def test_summary_matches_the_shared_one_and_adds_the_ampc_figures() -> None:
    records = [
        _record(0, _metrics(True, 0.1, 0.9), 0, 1.5, closure_normal=0.85, tilt=20.0),
        _record(1, _metrics(False, 0.2, 0.6), 2, 2.5, wave_offs=2, closure_normal=0.45,
                tilt=10.0),
        _record(2, _metrics(False, 0.9, 1.3), 0, 1.0, wave_offs=1, closure_normal=1.6,
                tilt=30.0),
        _record(3, _metrics(False, math.nan, math.nan, "lateral_error_too_large"), 1, 3.0),
    ]
    s = summarise(records)
    shared = shared_summarise([r.result for r in records])
    assert s["successes"] == shared.successes == 1
    assert (s["success_wilson_lo"], s["success_wilson_hi"]) == wilson_interval(1, 4)
    assert s["crossed"] == 3
    assert math.isclose(s["miss_median_m"], 0.2)
    assert math.isclose(s["miss_mean_m"], shared.miss_mean_m)
    assert math.isclose(s["miss_mean_m"], 0.4)
    assert math.isclose(s["closure_min_mps"], 0.6) and math.isclose(s["closure_max_mps"], 1.3)
    # The judged closure: run 1 crossed inside the radius too slowly along the plane normal;
    # run 2's too-fast crossing is outside the radius and not counted as a closure failure.
    assert (s["closure_too_slow"], s["closure_too_fast"]) == (1, 0)
    assert math.isclose(s["closure_normal_min_mps"], 0.45)
    assert math.isclose(s["closure_normal_max_mps"], 1.6)
    assert math.isclose(s["plane_tilt_mean_deg"], 20.0)
    assert s["fallback_cycles"] == 3
    assert s["deadline_misses"] == 0 + 1 + 2 + 3
    assert s["cycle_p99_ms_max"] == 3.0
    assert (s["wave_offs"], s["runs_with_wave_off"]) == (3, 2)
    assert math.isclose(s["rmse_x_m"], np.mean([0.2, 0.4, 0.6, 0.8]))
    assert breakaway_reasons(records) == {"lateral_error_too_large": 1}
    text = format_summary(s, "default", breakaway_reasons(records))
    assert "1/4 = 25.0 %" in text and "lateral_error_too_large: 1" in text
    assert "too slow 1, too fast 0" in text
    assert "wave-offs         3 in 2 runs" in text


def test_a_slow_crossing_is_judged_along_the_tilted_plane_normal() -> None:
    """Paper seed 4 crosses 0.10 m from the centre at 0.59 m/s along the tanker's track (inside
    the window) but fails: the capture plane leans about 12 degrees with the hose and the probe
    sinks relative to the drogue at the crossing, so the closure along the plane's normal, the
    one DESIGN §5 judges, is below 0.5 m/s. The record keeps both, and the plane-normal closure
    is the translational one, -(relative velocity) . n, to within the plane's turn over a tick.
    The probe, not latched, goes on past the plane, and the mode switch breaks away for it.
    Flown without the wave-off's look-ahead: with it the AMPC waves off twice and then docks,
    and the crossing this test judges is no longer flown."""
    params = replace(load_ampc_params(), wave_off_lookahead_s=0.0)
    record = run_seed(load_scenario("paper", ()), params, 4)
    m = record.result.metrics
    assert not m.success and m.miss_distance_m <= CAPTURE_RADIUS_M
    assert m.breakaway_reason == "probe_past_drogue_plane"
    assert CLOSURE_SPEED_MIN_MPS <= m.closure_speed_mps <= CLOSURE_SPEED_MAX_MPS
    assert record.closure_normal_mps < CLOSURE_SPEED_MIN_MPS
    assert 5.0 < record.plane_tilt_deg < 40.0
    # Relative velocity over the tick of the crossing from the trace, tanker frame.
    i = int(np.searchsorted(record.t_s, record.crossing_t_s))
    v_rel = (record.rel_tanker_m[i] - record.rel_tanker_m[i - 1]) / (
        record.t_s[i] - record.t_s[i - 1])
    tilt = math.radians(record.plane_tilt_deg)
    # Normal closure of a translation with the normal in the X-Z plane (its Y part is small).
    translational = v_rel[0] * math.cos(tilt) + v_rel[2] * math.sin(tilt)
    assert abs(translational - record.closure_normal_mps) < 0.1
    assert v_rel[2] < 0.0  # the probe sinks relative to the drogue: what costs the closure
    summary = summarise([record])
    assert (summary["closure_too_slow"], summary["closure_too_fast"]) == (1, 0)


def test_outputs_include_the_closure_plot(tmp_path: Path) -> None:
    """write_outputs writes the CSV with the judged closure and the three plots."""
    records = [
        _record(0, _metrics(True, 0.1, 0.9), 0, 1.5, closure_normal=0.85, tilt=20.0),
        _record(1, _metrics(False, 0.2, 0.6), 0, 1.5, closure_normal=0.45, tilt=10.0),
        _record(2, _metrics(False, math.nan, math.nan, "lateral_error_too_large"), 0, 1.5),
    ]
    csv_path, _ = write_outputs(records, summarise(records), tmp_path, "synthetic")
    header, *rows = csv_path.read_text(encoding="utf-8").splitlines()
    assert header.split(",")[-2:] == ["closure_normal_mps", "plane_tilt_deg"]
    assert rows[1].split(",")[-2:] == ["0.45", "10.0"]
    for name in ("campaign.png", "docking.png", "closure.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1000


def test_receiver_variation_is_validated_and_names_the_field(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """``-r group.name:=value`` changes one receiver parameter and nothing else; a bad one is
    refused before any run, naming the field."""
    assert build_receiver(()) is RECEIVER
    faster = build_receiver(["propulsion.time_constant_s:=0.3"])
    assert faster.propulsion.time_constant_s == 0.3
    assert faster.propulsion.max_thrust_n == RECEIVER.propulsion.max_thrust_n
    assert (faster.mass, faster.aero, faster.actuators) == (
        RECEIVER.mass, RECEIVER.aero, RECEIVER.actuators)
    with pytest.raises(ParameterError, match="propulsion"):
        build_receiver(["propulsion.time_constant_s:=-1.0"])
    assert main(["--seeds", "1", "-r", "propulsion.tau_s:=1.0"]) == 2
    assert "propulsion.tau_s" in capsys.readouterr().err


def test_a_faster_engine_turns_a_too_fast_crossing_into_a_docking() -> None:
    """Paper seed 18 crosses on the drogue's axis but far too fast (the basket swings up and aft
    in the last second, and the probe, following it up, closes along the tilted plane's normal
    at over 2 m/s): the throttle cannot slow the receiver through the engine's 1 s lag. The same
    run with a 0.3 s engine (plant and prediction model) docks: the failure is the receiver's
    X authority, not the controller's aim (experiments/ampc/README.md, "What limits docking").
    The mode switch's strike guard sees it coming and breaks away, but too late for the receiver
    to avoid the crossing: the strike is still counted."""
    scenario, params = load_scenario("paper", ()), load_ampc_params()
    shipped = run_seed(scenario, params, 18)
    m = shipped.result.metrics
    assert not m.success and m.miss_distance_m <= CAPTURE_RADIUS_M
    assert m.breakaway_reason == "closure_too_fast"
    assert shipped.closure_normal_mps > CLOSURE_SPEED_MAX_MPS
    fast = run_seed(scenario, params, 18, build_receiver(["propulsion.time_constant_s:=0.3"]))
    assert fast.result.metrics.success
    assert fast.closure_normal_mps <= CLOSURE_SPEED_MAX_MPS
