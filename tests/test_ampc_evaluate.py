"""The AMPC campaign wrapper on the shared runner: its summary agrees with the shared
montecarlo summary (success, Wilson interval, means) and adds median/p95 miss over the runs that
crossed, the AMPC's counters and the breakaway reasons. Synthetic per-run metrics: no flight."""

from __future__ import annotations

import math

import numpy as np
from refuel_ampc_node.evaluate_docking import (
    RunRecord,
    breakaway_reasons,
    format_summary,
    summarise,
)
from refuel_bringup.evaluation import DockingMetrics, wilson_interval
from refuel_bringup.montecarlo import RunResult
from refuel_bringup.montecarlo import summarise as shared_summarise


def _metrics(success: bool, miss: float, closure: float, breakaway: str = "") -> DockingMetrics:
    return DockingMetrics(
        success=success, crossed=math.isfinite(miss), miss_distance_m=miss,
        closure_speed_mps=closure, breakaway=bool(breakaway), breakaway_reason=breakaway,
        time_to_dock_s=12.0 if success else math.nan, rmse_x_m=0.5, rmse_y_m=0.4, rmse_z_m=0.3,
        overshoot_y_m=0.1, overshoot_z_m=0.1, pitch_std_deg=1.0, energy_rad2s=0.1,
        saturation_rate=0.0, duration_s=20.0,
    )


def _record(seed: int, metrics: DockingMetrics, fallbacks: int, p99: float,
            wave_offs: int = 0) -> RunRecord:
    t = np.linspace(0.0, 1.0, 5)
    return RunRecord(RunResult(seed, "ampc", metrics), 0.2 * (seed + 1), fallbacks, p99, seed,
                     t, np.zeros((5, 3)), wave_offs=wave_offs)


def test_summary_matches_the_shared_one_and_adds_the_ampc_figures() -> None:
    records = [
        _record(0, _metrics(True, 0.1, 0.9), 0, 1.5),
        _record(1, _metrics(True, 0.2, 1.1), 2, 2.5, wave_offs=2),
        _record(2, _metrics(False, 0.9, 1.3), 0, 1.0, wave_offs=1),
        _record(3, _metrics(False, math.nan, math.nan, "lateral_error_too_large"), 1, 3.0),
    ]
    s = summarise(records)
    shared = shared_summarise([r.result for r in records])
    assert s["successes"] == shared.successes == 2
    assert (s["success_wilson_lo"], s["success_wilson_hi"]) == wilson_interval(2, 4)
    assert s["crossed"] == 3
    assert math.isclose(s["miss_median_m"], 0.2)
    assert math.isclose(s["miss_mean_m"], shared.miss_mean_m)
    assert math.isclose(s["miss_mean_m"], 0.4)
    assert math.isclose(s["closure_min_mps"], 0.9) and math.isclose(s["closure_max_mps"], 1.3)
    assert s["fallback_cycles"] == 3
    assert s["deadline_misses"] == 0 + 1 + 2 + 3
    assert s["cycle_p99_ms_max"] == 3.0
    assert (s["wave_offs"], s["runs_with_wave_off"]) == (3, 2)
    assert math.isclose(s["rmse_x_m"], np.mean([0.2, 0.4, 0.6, 0.8]))
    assert breakaway_reasons(records) == {"lateral_error_too_large": 1}
    text = format_summary(s, "default", breakaway_reasons(records))
    assert "2/4 = 50.0 %" in text and "lateral_error_too_large: 1" in text
    assert "wave-offs         3 in 2 runs" in text
