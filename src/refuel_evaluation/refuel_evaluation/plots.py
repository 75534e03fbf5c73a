"""Plots of a docking run: probe-tip error against the drogue over time, and the commands."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from refuel_core.constants import CAPTURE_RADIUS_M, RAD_TO_DEG, SURFACE_LIMIT_RAD
from refuel_core.trace import RunTrace

from refuel_evaluation.metrics import DockingMetrics


def plot_run(trace: RunTrace, metrics: DockingMetrics, path: Path, title: str = "") -> Path:
    """Write a PNG with X/Y/Z error (tanker frame), radial error and surface commands."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = trace.t_s - trace.t_s[0]
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    ax = axes[0]
    ax.plot(t, trace.rel_tanker_m[:, 0], label="X (fwd)")
    ax.set_ylabel("probe - drogue X [m]")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.legend(loc="lower right")
    ax = axes[1]
    ax.plot(t, trace.rel_tanker_m[:, 1], label="Y (left)")
    ax.plot(t, trace.rel_tanker_m[:, 2], label="Z (up)")
    radial = np.hypot(trace.rel_tanker_m[:, 1], trace.rel_tanker_m[:, 2])
    ax.plot(t, radial, "k--", lw=0.8, label="radial")
    ax.axhspan(-CAPTURE_RADIUS_M, CAPTURE_RADIUS_M, color="g", alpha=0.15, label="capture radius")
    ax.set_ylabel("lateral / vertical [m]")
    ax.legend(loc="upper right", ncol=4, fontsize=8)
    ax = axes[2]
    tc = trace.command_t_s - trace.t_s[0]
    for i, name in enumerate(("elevator", "aileron", "rudder")):
        ax.plot(tc, trace.surfaces_cmd_rad[:, i] * RAD_TO_DEG, label=name)
    for sign in (-1, 1):
        ax.axhline(sign * SURFACE_LIMIT_RAD * RAD_TO_DEG, color="r", lw=0.8, ls=":")
    ax.set_ylabel("surface command [deg]")
    ax.set_xlabel("time [s]")
    ax.legend(loc="upper right", ncol=3, fontsize=8)
    outcome = (
        "docked"
        if metrics.success
        else ("breakaway: " + metrics.breakaway_reason if metrics.breakaway else "no contact")
    )
    miss = (
        f", miss {metrics.miss_distance_m:.2f} m at {metrics.closure_speed_mps:.2f} m/s"
        if metrics.crossed
        else ""
    )
    fig.suptitle(f"{title} — {outcome}{miss}")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
