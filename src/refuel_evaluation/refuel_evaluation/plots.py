"""Plots of a run: the docking errors and commands of a trace (:func:`plot_run`), and from a
mission bag the approach in top and side view with the hose and the vortex cores, and the
timeline of modes, errors and commands (:func:`plot_mission`)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from refuel_core.constants import (
    CAPTURE_RADIUS_M,
    HANDOVER_RANGE_M,
    RAD_TO_DEG,
    SURFACE_LIMIT_RAD,
)
from refuel_core.records import Mode
from refuel_core.scenario import ScenarioParams
from refuel_core.trace import RunTrace
from refuel_core.wind.wake import BurnhamHallockWake

from refuel_evaluation.metrics import DockingMetrics
from refuel_evaluation.mission_picture import (
    MissionPicture,
    picture_from_bag,
    wake_cores_tanker_m,
)

FloatArray = npt.NDArray[np.float64]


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


#: Colour of each mode in the timeline.
MODE_COLOURS: dict[Mode, str] = {
    Mode.RENDEZVOUS: "tab:blue",
    Mode.DOCKING: "tab:orange",
    Mode.CONTACT: "tab:green",
    Mode.BREAKAWAY: "tab:red",
}
#: Room around the flown paths in the approach views [m].
VIEW_MARGIN_M = 5.0


def _event_lines(ax: Any, picture: MissionPicture, t0_s: float) -> None:
    """Vertical lines at the handover, the crossing and the breakaway."""
    marks = (("handover", picture.handover_t_s, "tab:orange"),
             ("crossing", picture.crossing_t_s, "tab:green"),
             ("breakaway", picture.breakaway_t_s, "tab:red"))
    for label, t, colour in marks:
        if math.isfinite(t):
            ax.axvline(t - t0_s, color=colour, lw=0.9, ls="--", label=label)


def plot_mission(picture: MissionPicture, out_dir: Path, title: str = "",
                 cores_m: FloatArray | None = None) -> tuple[Path, Path]:
    """Write ``approach.png`` (top and side view in the tanker frame: probe-tip and drogue
    paths, the hose at the handover and at the end of the approach, the vortex cores
    ``cores_m`` (S, 2, 3) when given) and ``timeline.png`` (mode timeline with handover,
    crossing and breakaway; range; lateral and vertical error against the capture radius;
    surfaces and throttle against their limits) into ``out_dir``; returns both paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = float(picture.t_s[0])
    # The hose at the handover (or the start) and at the crossing, breakaway or end.
    first = picture.handover_t_s if math.isfinite(picture.handover_t_s) else t0
    last = next((t for t in (picture.crossing_t_s, picture.breakaway_t_s) if math.isfinite(t)),
                float(picture.t_s[-1]))
    snapshots = [(first, "hose at handover" if first > t0 else "hose at start", "0.6"),
                 (last, "hose at end of approach", "k")]
    fig, axes = plt.subplots(2, 1, figsize=(10, 8), sharex=True)
    for ax, axis, label in ((axes[0], 1, "Y left [m]"), (axes[1], 2, "Z up [m]")):
        if cores_m is not None:
            for core, name in ((0, "port core"), (1, "starboard core")):
                ax.plot(cores_m[:, core, 0], cores_m[:, core, axis], color="tab:red", ls=":",
                        lw=1.2, label=name)
        for t, name, colour in snapshots:
            i = int(np.argmin(np.abs(picture.t_s - t)))
            ax.plot(picture.hose_m[i, :, 0], picture.hose_m[i, :, axis], color=colour, lw=1.0,
                    marker=".", ms=3, label=name)
        ax.plot(picture.drogue_m[:, 0], picture.drogue_m[:, axis], color="tab:purple", lw=0.8,
                label="drogue")
        ax.plot(picture.probe_m[:, 0], picture.probe_m[:, axis], color="tab:blue", lw=1.2,
                label="probe tip")
        ax.plot(picture.probe_m[0, 0], picture.probe_m[0, axis], "o", color="tab:blue", ms=5)
        ax.plot(0.0, 0.0, "k^", ms=8, label="tanker reference point")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    x_lo = float(np.nanmin(picture.probe_m[:, 0])) - VIEW_MARGIN_M
    axes[1].set_xlim(x_lo, VIEW_MARGIN_M)
    axes[1].set_xlabel("X forward of the tanker [m]")
    axes[0].set_title("top view")
    axes[1].set_title("side view")
    axes[0].legend(loc="upper left", fontsize=7, ncol=3)
    fig.suptitle(title)
    fig.tight_layout()
    approach = out_dir / "approach.png"
    fig.savefig(approach, dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True,
                             gridspec_kw={"height_ratios": [0.5, 1, 1, 1.2]})
    ax = axes[0]
    for span in picture.modes:
        ax.broken_barh([(span.t0_s - t0, span.t1_s - span.t0_s)], (0, 1),
                       color=MODE_COLOURS[span.mode])
    for mode, colour in MODE_COLOURS.items():
        ax.plot([], [], color=colour, lw=6, label=mode.value)
    ax.set_yticks([])
    ax.set_ylabel("mode")
    ax.legend(loc="upper left", ncol=4, fontsize=7)
    rel = picture.probe_m - picture.drogue_m
    t_rel = picture.t_s - t0
    ax = axes[1]
    ax.plot(t_rel, np.linalg.norm(rel, axis=1), color="k", lw=1.0, label="range")
    ax.plot(t_rel, -rel[:, 0], color="tab:blue", lw=0.8, label="behind the drogue (-X)")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_ylabel("probe to drogue [m]")
    _event_lines(ax, picture, t0)
    ax.legend(loc="upper right", fontsize=7, ncol=2)
    ax = axes[2]
    ax.plot(t_rel, rel[:, 1], label="Y (left)")
    ax.plot(t_rel, rel[:, 2], label="Z (up)")
    ax.axhspan(-CAPTURE_RADIUS_M, CAPTURE_RADIUS_M, color="g", alpha=0.15, label="capture radius")
    # Scaled to the docking approach: within the handover range, up to the end of the approach.
    near = (np.abs(rel[:, 0]) <= HANDOVER_RANGE_M) & (picture.t_s <= last)
    if near.any():
        span_m = float(np.nanmax(np.abs(rel[near, 1:]))) + CAPTURE_RADIUS_M
        ax.set_ylim(-span_m, span_m)
    ax.set_ylabel("error [m] (within 10 m)")
    _event_lines(ax, picture, t0)
    ax.legend(loc="upper right", fontsize=7, ncol=3)
    ax = axes[3]
    tc = picture.command_t_s - t0
    for i, name in enumerate(("elevator", "aileron", "rudder")):
        ax.plot(tc, picture.surfaces_rad[:, i] * RAD_TO_DEG, lw=0.8, label=name)
    for sign in (-1, 1):
        ax.axhline(sign * SURFACE_LIMIT_RAD * RAD_TO_DEG, color="r", lw=0.8, ls=":")
    ax.set_ylabel("surface [deg] (limits dotted)")
    ax.set_xlabel("time [s]")
    ax.legend(loc="upper left", fontsize=7, ncol=3)
    thr = ax.twinx()
    thr.plot(tc, picture.throttle, color="0.4", lw=0.8)
    thr.set_ylim(-0.05, 1.05)
    thr.set_ylabel("throttle [-] (grey, 0..1)")
    fig.suptitle(title)
    fig.tight_layout()
    timeline = out_dir / "timeline.png"
    fig.savefig(timeline, dpi=110)
    plt.close(fig)
    return approach, timeline


def plot_mission_bag(bag: Path, title: str = "",
                     scenario: ScenarioParams | None = None) -> tuple[Path, Path]:
    """:func:`plot_mission` of the bag at ``bag`` into the bag's folder; the vortex cores are
    drawn from ``scenario``'s wake when it has one (the bag does not hold the wake)."""
    picture = picture_from_bag(bag)
    cores = None
    if scenario is not None and scenario.wind.wake_enabled:
        tanker = scenario.tanker()
        behind_m = max(VIEW_MARGIN_M, -float(np.nanmin(picture.probe_m[:, 0])) + VIEW_MARGIN_M)
        cores = wake_cores_tanker_m(BurnhamHallockWake(tanker, scenario.wind.wake), tanker,
                                    behind_m)
    return plot_mission(picture, bag, title, cores)
