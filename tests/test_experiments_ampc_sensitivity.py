"""The receiver sensitivity study's pieces: value parsing, the table and the plot (synthetic
campaign summaries), and a value at fault refused before any run. The flown effect of the
engine's lag is tested in test_experiments_ampc_evaluate.py (seed 18)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from experiments.ampc.sensitivity import (
    SUMMARY_COLUMNS,
    SensitivityPoint,
    main,
    parse_values,
    plot_points,
    write_table,
)


def _summary(successes: int, runs: int, spread: float) -> dict[str, float]:
    summary = {c: 0.0 for c in SUMMARY_COLUMNS}
    summary.update(runs=float(runs), successes=float(successes), success_rate=successes / runs,
                   success_wilson_lo=0.8 * successes / runs,
                   success_wilson_hi=min(1.0, 1.1 * successes / runs),
                   closure_normal_mean_mps=0.9, closure_normal_min_mps=0.9 - spread,
                   closure_normal_max_mps=0.9 + spread)
    return summary


def test_values_parse_or_fail_clearly() -> None:
    assert parse_values("1.0, 0.5,0.3") == (1.0, 0.5, 0.3)
    for bad in ("", "1.0,x", "nan", "1.0,inf"):
        with pytest.raises(ValueError, match="values"):
            parse_values(bad)


def test_table_and_plot(tmp_path: Path) -> None:
    points = [SensitivityPoint(1.0, _summary(91, 100, 1.2)),
              SensitivityPoint(0.3, _summary(99, 100, 0.45))]
    table = tmp_path / "sensitivity.csv"
    write_table(points, "propulsion.time_constant_s", table)
    rows = list(csv.DictReader(table.open(encoding="utf-8")))
    assert [float(r["propulsion.time_constant_s"]) for r in rows] == [1.0, 0.3]
    assert [int(float(r["successes"])) for r in rows] == [91, 99]
    assert math.isclose(float(rows[1]["closure_normal_max_mps"]), 1.35)
    png = tmp_path / "sensitivity.png"
    plot_points(points, "propulsion.time_constant_s", png, "synthetic")
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1000


@pytest.mark.parametrize(("args", "named"), [
    (["--values", "1.0,-2.0"], "propulsion"),
    (["--parameter", "propulsion.lag_s", "--values", "0.5"], "propulsion.lag_s"),
    (["--values", "fast"], "values"),
])
def test_a_value_at_fault_is_refused_before_any_run(
    args: list[str], named: str, tmp_path: Path, capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path / "study"
    assert main([*args, "--out", str(out)]) == 2
    assert named in capsys.readouterr().err
    assert not out.exists()
