"""Monte Carlo campaigns: seeded, reproducible, the same runs in a pool as one by one, and a
summary whose success interval is the Wilson interval."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from refuel_core.scenarios import load_scenario
from refuel_evaluation.campaign import markdown_table, run_campaign, summarise
from refuel_evaluation.metrics import wilson_interval

SHORT = ("time_limit_s:=2.0",)


def test_campaign_is_reproducible_and_pool_equals_serial() -> None:
    scenario = load_scenario("default", SHORT)
    serial = run_campaign(scenario, "pid", [0, 1], workers=1, progress=False)
    pooled = run_campaign(scenario, "pid", [0, 1], workers=2, progress=False)
    assert [r.seed for r in pooled] == [0, 1]
    for a, b in zip(serial, pooled, strict=True):
        for key, value in a.metrics.as_dict().items():
            other = b.metrics.as_dict()[key]
            same_nan = isinstance(value, float) and math.isnan(value) and math.isnan(other)
            assert same_nan or value == other, key
    # Different seeds are different runs (start offset and turbulence follow the seed).
    assert serial[0].metrics.rmse_y_m != serial[1].metrics.rmse_y_m
    summary = summarise(serial)
    assert summary.runs == 2 and summary.controller == "pid"
    assert summary.success_ci95 == wilson_interval(summary.successes, 2)
    assert "| pid |" in markdown_table([summary])


def test_wilson_interval_against_hand_values() -> None:
    # 98 of 100: p = 0.98, z = 1.96 -> (0.9300, 0.9945) (Wilson 1927; e.g. Newcombe 1998 Table I).
    lo, hi = wilson_interval(98, 100)
    assert lo == pytest.approx(0.9300, abs=5e-4) and hi == pytest.approx(0.9945, abs=5e-4)
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=5e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_summary_counts_breakaway_causes_and_strikes() -> None:
    scenario = load_scenario("default", SHORT)
    flown = run_campaign(scenario, "pid", [0], workers=1, progress=False)[0]
    # The short run ends in a time-limit breakaway; the counts start from a run without one.
    base = replace(flown, metrics=replace(flown.metrics, breakaway=False, breakaway_reason=""))
    broke = replace(base, metrics=replace(base.metrics, breakaway=True,
                                          breakaway_reason="probe_past_drogue_plane"))
    struck = replace(base, crossing_outcome="closure_too_fast")
    fine = replace(base, crossing_outcome="captured")
    summary = summarise([broke, broke, struck, fine])
    assert summary.breakaways == 2
    assert summary.as_json()["breakaway_causes"] == {"probe_past_drogue_plane": 2}
    assert summary.unsafe_contacts == 1 and summary.as_json()["unsafe_contacts"] == 1
    assert struck.unsafe_contact and not fine.unsafe_contact
