"""The crosswind study's command: one controller's requested aileron plotted and written."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from experiments.baselines.crosswind import main as crosswind_main


def test_crosswind_script_writes_the_aileron_plot(tmp_path: Path) -> None:
    out = tmp_path / "cw"
    assert crosswind_main(["--out", str(out), "--controllers", "pid", "--no-windup-variant",
                           "--set", "time_limit_s:=14.0"]) == 0
    assert (out / "crosswind_aileron.png").stat().st_size > 10_000
    with (out / "crosswind_runs.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t_s"]) for r in rows])
    ail = np.array([float(r["aileron_cmd_rad"]) for r in rows])
    assert {r["controller"] for r in rows} == {"pid"}
    # One row per 50 Hz command from the handover to the end of the run (time limit 14 s or
    # earlier end), finite and within what the plot shows.
    assert t[0] == 0.0 and np.all(np.diff(t) > 0.0) and t[-1] <= 14.0
    assert np.all(np.isfinite(ail))
