"""Relative navigation: the drogue as the controllers see it (DESIGN §3 "Sensing").

The simulation's drogue state is truth; the mode switch, the capture detector and every metric
use it. The controllers may instead see a *measured* drogue. A relative navigation measures the
drogue against the receiver, so what is late is the drogue's position and velocity *relative to
the receiver's probe tip* (both fly at 120 m/s: an absolute position one period late would be
2.4 m behind): the measurement of step k is the receiver's own state of step k plus the relative
state of ``latency_s`` ago (whole control periods),

    p_meas(k) = p_tip(k) + (p_drogue - p_tip)(k - d) + n_p,
    v_meas(k) = v_cg(k) + (v_drogue - v_cg)(k - d) + n_v,

with white Gaussian noise n_p, n_v (the receiver's own navigation is taken as exact). The
position error shifts the hose points with the drogue, so the drogue's axis (the last hose
link) is seen undisturbed. The state carries step k's time.

Presets (``SensingPreset``): ``truth`` (no sensor: every published figure of this project so
far), ``modest`` and ``poor``. Their numbers are assumptions of this project, not taken from a
cited sensor: ``modest`` is a relative-navigation error of 2 cm and 5 cm/s (1 sigma per axis)
one control period late, the order of a stereo-vision or differential-GNSS solution at the last
10 m; ``poor`` is 5 cm, 15 cm/s and 0.1 s late. Explicit ``position_noise_m``,
``velocity_noise_mps`` and ``latency_s`` replace the preset's values one by one.

The noise of step k is drawn from a generator seeded by (run seed, a stream constant, k), so a
step measured twice gives the same answer and the graph's drogue node and the in-process runner
see the same measurement for the same seed whatever else they draw.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, replace

import numpy as np

from refuel_core.params import ParameterError, param
from refuel_core.records import AircraftState, DrogueState

#: Stream constant of the sensor's random draws (independent of the run's other draws).
SENSING_STREAM = 52_511


class SensingPreset(enum.Enum):
    """What the controllers see of the drogue (see the module docstring for the numbers)."""

    TRUTH = "truth"
    MODEST = "modest"
    POOR = "poor"


#: (position noise [m], velocity noise [m/s], latency [s]) of each preset, 1 sigma per axis.
PRESET_VALUES: dict[SensingPreset, tuple[float, float, float]] = {
    SensingPreset.TRUTH: (0.0, 0.0, 0.0),
    SensingPreset.MODEST: (0.02, 0.05, 0.02),
    SensingPreset.POOR: (0.05, 0.15, 0.10),
}


@dataclass(frozen=True)
class SensingParams:
    """Relative navigation of the drogue (scenario group ``sensing``)."""

    preset: SensingPreset = param(SensingPreset.TRUTH, "truth, modest or poor")
    position_noise_m: float | None = param(
        None, "explicit 1-sigma noise per axis of the drogue position [m] (None: preset)",
        low=0.0, high=10.0)
    velocity_noise_mps: float | None = param(
        None, "explicit 1-sigma noise per axis of the drogue velocity [m/s] (None: preset)",
        low=0.0, high=10.0)
    latency_s: float | None = param(
        None, "explicit age of the measurement [s], rounded to whole control periods "
        "(None: preset)", low=0.0, high=2.0)

    def __post_init__(self) -> None:
        if not isinstance(self.preset, SensingPreset):
            raise ParameterError("preset", f"expected a SensingPreset, got {self.preset!r}")
        for name in ("position_noise_m", "velocity_noise_mps", "latency_s"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(name, f"must be finite and >= 0, got {value!r}")

    def resolved(self) -> tuple[float, float, float]:
        """(position noise [m], velocity noise [m/s], latency [s]) after the explicit values."""
        base = PRESET_VALUES[self.preset]
        explicit = (self.position_noise_m, self.velocity_noise_mps, self.latency_s)
        pos, vel, lat = (b if e is None else float(e) for b, e in zip(base, explicit, strict=True))
        return pos, vel, lat

    @property
    def is_truth(self) -> bool:
        """True when the controllers see the truth (no noise, no latency)."""
        return self.resolved() == (0.0, 0.0, 0.0)


class RelativeNavigation:
    """The measured drogue of every lockstep step (see the module docstring).

    ``RelativeNavigation(params, control_period_s, seed)``; :meth:`measure` takes the truth and
    the receiver of step k and returns the measurement of step k, or None when it cannot be
    formed (a missing drogue or receiver state where the relative state is needed).
    """

    def __init__(self, params: SensingParams, control_period_s: float, seed: int) -> None:
        if not (math.isfinite(control_period_s) and control_period_s > 0.0):
            raise ValueError(f"control_period_s must be positive, got {control_period_s!r}")
        self.params = params
        self.position_noise_m, self.velocity_noise_mps, latency_s = params.resolved()
        #: The relative state's age in whole control periods.
        self.delay_steps = int(round(latency_s / control_period_s))
        self.seed = int(seed)
        #: True when :meth:`measure` returns its input unchanged (the parameters' verdict, the
        #: one the launch remaps by, even for a latency that rounds to no period).
        self.is_truth = params.is_truth
        self._history: dict[int, tuple[DrogueState | None, AircraftState | None]] = {}

    def measure(self, truth: DrogueState | None, step: int,
                receiver: AircraftState | None) -> DrogueState | None:
        """The measurement of ``step`` from that step's truth and receiver (``receiver`` may be
        None when the relative state of this very step is used: no latency, or before there is
        a history; states of earlier steps are kept for the latency, and before there are
        enough, the oldest one seen stands in)."""
        if self.is_truth:
            return truth
        self._history[step] = (truth, receiver)
        for old in [k for k in self._history if k < step - self.delay_steps]:
            del self._history[old]
        src_step = min(k for k in self._history if k >= step - self.delay_steps)
        source, source_receiver = self._history[src_step]
        if source is None or truth is None:
            return None
        shift_pos, shift_vel = np.zeros(3), np.zeros(3)
        if src_step != step:
            if receiver is None or source_receiver is None:
                return None
            shift_pos = receiver.probe_tip_ned_m - source_receiver.probe_tip_ned_m
            shift_vel = receiver.vel_ned_mps - source_receiver.vel_ned_mps
        rng = np.random.default_rng([self.seed, SENSING_STREAM, step])
        d_pos = shift_pos + rng.normal(scale=self.position_noise_m, size=3)
        d_vel = shift_vel + rng.normal(scale=self.velocity_noise_mps, size=3)
        return replace(
            source,
            t_s=truth.t_s,
            pos_ned_m=source.pos_ned_m + d_pos,
            vel_ned_mps=source.vel_ned_mps + d_vel,
            hose_points_ned_m=source.hose_points_ned_m + d_pos,
        )


__all__ = ["PRESET_VALUES", "RelativeNavigation", "SensingParams", "SensingPreset"]
