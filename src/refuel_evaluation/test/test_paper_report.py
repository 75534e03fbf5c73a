"""``refuel paper``'s report (refuel_evaluation.paper): the layout of a tiny report that really
flies every campaign (1 run each, capped at a few seconds), and its configuration checks."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from refuel_evaluation.paper import (
    CROSSWIND_CONTROLLERS,
    FIGURE_FILES,
    JSON_FILE,
    PAPER_FIGURES,
    REPORT_ENTRIES,
    REPORT_FILE,
    REPORT_SEED_BASE,
    PaperReport,
    PaperReportConfig,
    ReportGroup,
    run_paper_report,
    write_report,
)

#: Cap of every run of the tiny report [s]: long enough for the controllers to command and the
#: figures to be finite, short enough for seconds per run.
TINY_TIME_LIMIT_S = 2.0


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> tuple[PaperReport, Path]:
    config = PaperReportConfig(runs=1, workers=1, time_limit_s=TINY_TIME_LIMIT_S)
    report = run_paper_report(config, progress=False)
    out = tmp_path_factory.mktemp("paper")
    write_report(report, out)
    return report, out


def test_the_default_seed_base_is_outside_every_design_seed() -> None:
    design = [range(0, 100), range(1000, 2_000_000), range(5000, 5003), range(777000, 777020),
              range(888000, 888030), range(999000, 999040),
              range(2026000, 2026100)]  # the retired report base (docs/seeds.md)
    assert PaperReportConfig().seed_base == REPORT_SEED_BASE
    assert all(REPORT_SEED_BASE + i not in r for r in design for i in range(100))
    assert REPORT_SEED_BASE not in (424243, 5151)


def test_every_campaign_flies_its_runs(tiny: tuple[PaperReport, Path]) -> None:
    report, _ = tiny
    assert list(report.results) == [e.name for e in REPORT_ENTRIES]
    for name, results in report.results.items():
        assert [r.seed for r in results] == [REPORT_SEED_BASE]
        assert results[0].metrics.duration_s > 0.5, name
    assert report.scenarios["sac-ampc"].phase.value == "full"
    assert report.scenarios["sac-pid"] == report.scenarios["sac-ampc"]
    assert report.scenarios["pid"].phase.value == "docking"
    assert [r.controller for r in report.crosswind] == list(CROSSWIND_CONTROLLERS)
    assert all(r.max_aileron_deg > 0.0 for r in report.crosswind)


def test_the_report_has_the_papers_tables_beside_ours(tiny: tuple[PaperReport, Path]) -> None:
    _, out = tiny
    text = (out / REPORT_FILE).read_text()
    for heading in ("## Table 2", "## Table 3", "## Behind the SAC rendezvous",
                    "## Fair baselines", "## Ablations", "## Crosswind at 12 s",
                    "## SAC versus DDPG"):
        assert heading in text
    # Which comparison is the paper's, and the other one beside it.
    assert "the way we read the paper" in text and "the other reading" in text
    for figures in PAPER_FIGURES.values():
        assert figures.label in text
    # The paper's figures beside ours, both rules, both RMSE windows, a note per row.
    assert "/ 1.45" in text and "/ 0.35" in text and "/ 98.0 %" in text
    assert "(paper's rule)" in text and "(our rule)" in text
    assert "full-phase RMSE" in text and "where we differ and why" in text
    assert "Terminal miss (m)" in text and "35 deg" in text
    assert f"capped at {TINY_TIME_LIMIT_S} s" in text
    table2 = [line for line in text.splitlines() if line.startswith("| Conventional PID")]
    assert len(table2) == 1 and table2[0].count("|") == 9 and "Our PID" in table2[0]
    for entry in REPORT_ENTRIES:
        if entry.group is not ReportGroup.PAPER:
            assert f"| `{entry.name}` |" in text
    for name in FIGURE_FILES.values():
        assert (out / name).stat().st_size > 0, name
        assert f"({name})" in text


def test_the_json_has_every_controller_with_the_papers_figures(
        tiny: tuple[PaperReport, Path]) -> None:
    _, out = tiny
    doc = json.loads((out / JSON_FILE).read_text())
    assert doc["seed_base"] == REPORT_SEED_BASE and doc["runs"] == 1
    assert set(doc["controllers"]) == {e.name for e in REPORT_ENTRIES}
    fuzzy = doc["controllers"]["fuzzy_pid"]
    assert fuzzy["paper"]["success_rate"] == 0.76
    for key in ("success_ci95", "success_ci95_paper_rule", "rmse_m", "rmse_full_phase_m",
                "miss_distance_m", "group"):
        assert key in fuzzy
    assert doc["controllers"]["ampc_paper"]["paper"] is None
    assert len(doc["crosswind"]) == len(CROSSWIND_CONTROLLERS)


@pytest.mark.parametrize(("field", "value"), [("runs", 0), ("ablation_runs", 0),
                                              ("seed_base", -1), ("workers", 0),
                                              ("time_limit_s", 0.0)])
def test_a_bad_configuration_names_its_field(field: str, value: float) -> None:
    kwargs: dict[str, Any] = {field: value}
    with pytest.raises(ValueError, match=field):
        PaperReportConfig(**kwargs)


def test_side_groups_fly_at_most_fifty_runs_by_default() -> None:
    config = PaperReportConfig(runs=100)
    by_group = {e.group: len(config.seeds_of(e)) for e in REPORT_ENTRIES}
    assert by_group == {ReportGroup.PAPER: 100, ReportGroup.BEHIND_SAC: 50,
                        ReportGroup.FAIR: 50, ReportGroup.ABLATION: 50}
    assert PaperReportConfig(runs=100, ablation_runs=100).side_runs == 100
    assert PaperReportConfig(runs=3).side_runs == 3
