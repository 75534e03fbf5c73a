"""A hand-written reference guidance law in the SAC's own action space [psi_dot, theta_dot, a].

Two uses: (1) a feasibility check and yardstick of the environment (what a plain feedback law
achieves through the same guidance tracker, wake and turbulence), and (2) demonstrations that
seed the replay buffer and initialise the actor by behaviour cloning
(:mod:`refuel_sac_training.train`, ``--demonstrations``; Vecerik et al., "Leveraging
demonstrations for deep RL on robotics problems with sparse rewards", 2017; Nair et al.,
"Overcoming exploration in RL with demonstrations", ICRA 2018).

The law works on the observed relative state (9,) of
:func:`refuel_sac_node.geometry.relative_state` (probe minus the low-passed drogue target of
:mod:`refuel_sac_node.target_filter`, in the tanker frame, X fwd, Y left, Z up):

* lateral: a desired lateral closing speed v_y* = sat(-k_y dy) and a turn-rate command
  psi_dot = k_v (dv - v_y*) / V. Heading to the right of track (psi > 0) drives the probe to
  -Y at V psi, so d(dv)/dt = -V psi_dot: this closes a first-order loop on dv with bandwidth
  k_v, and the wake's outward cross-flow (a lateral instability of about 0.25 1/s below the
  vortex pair) is rejected through the measured dv;
* vertical: a desired climb rate v_z* = sat(-k_z (dz + h_b)), with h_b the stand-off below
  the drogue (``approach_below_m``: the paper's approach from below, with margin under the
  corridor ceiling; the gate accepts |dz| <= 2 m), and a pitch-rate command
  theta_dot = k_w (v_z* - dw) - k_d d(dw)/dt: an integral-like loop on the climb rate (the
  flight path follows pitch) with a rate term that damps the gust-driven heave; d(dw)/dt is the
  difference of dw between two decisions (the law keeps the last dw);
* along track: a closure speed u* = sat(k_x |dx|) between ``closure_min_mps`` and
  ``closure_max_mps``, slowed to ``align_closure_mps`` inside ``align_range_m`` while the
  probe is outside ``align_tol_m`` laterally or vertically (wait for alignment rather than
  miss the gate); a = k_u (u* - du).

The lateral and along-track gains were chosen by hand, the vertical ones (k_z, its limit, k_w,
k_d, h_b) by a random search of 49 draws over 30 episodes (reset seeds 300,000,000 + j, disjoint
from the training, demonstration, validation and evaluation seeds), then checked with the
shipped target filter on 120 more (300,000,100 + j and 300,000,200 + j, 60 each): 119/120 at
the gate with the full hose. They are our choice, not the paper's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from refuel_sac_node.geometry import ACTION_DIM, STATE_DIM

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class ReferenceGuidanceGains:
    """Gains and limits of :class:`ReferenceGuidance` (module docstring for the loops)."""

    airspeed_mps: float = 120.0  # the tanker's speed (paper §5: 120 m/s), scales psi_dot
    lateral_gain_per_s: float = 0.25  # k_y: desired lateral speed per metre of dy [1/s]
    lateral_speed_max_mps: float = 2.0  # |v_y*| limit [m/s]
    lateral_velocity_gain_per_s: float = 0.6  # k_v: bandwidth of the dv loop [1/s]
    vertical_gain_per_s: float = 0.15  # k_z: desired climb rate per metre of dz [1/s]
    vertical_speed_max_mps: float = 2.5  # |v_z*| limit [m/s]
    climb_rate_gain_radpm: float = 0.0093  # k_w: pitch rate per m/s of climb-rate error [rad/m]
    climb_accel_gain_rad_s_pm: float = 0.0076  # k_d: pitch rate per m/s^2 of heave [rad s/m]
    approach_below_m: float = 0.75  # h_b: stand-off below the drogue [m]
    closure_gain_per_s: float = 0.12  # k_x: closure speed per metre of range [1/s]
    closure_min_mps: float = 1.0  # closure speed floor far out [m/s]
    closure_max_mps: float = 4.0  # closure speed cap [m/s]
    align_range_m: float = 20.0  # inside this |dx|, wait for alignment [m]
    align_tol_m: float = 1.2  # |dy|, |dz| above this count as not aligned [m]
    align_closure_mps: float = 0.3  # closure speed while waiting for alignment [m/s]
    speed_gain_per_s: float = 0.8  # k_u: acceleration per m/s of closure error [1/s]

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"ReferenceGuidanceGains.{name} must be finite and >= 0")
        if self.airspeed_mps <= 0.0:
            raise ValueError("ReferenceGuidanceGains.airspeed_mps must be > 0")


class ReferenceGuidance:
    """The reference law (module docstring). Call :meth:`reset` at an episode start, then
    :meth:`action` once per decision with the raw state (9,); returns the normalised action (3,)
    in [-1, 1] for the action scales (3,) [rad/s, rad/s, m/s^2] given at construction."""

    def __init__(
        self,
        action_scales: npt.ArrayLike,
        decision_dt_s: float,
        gains: ReferenceGuidanceGains | None = None,
    ) -> None:
        self.scales = np.asarray(action_scales, dtype=np.float64).reshape(ACTION_DIM)
        if not (np.isfinite(self.scales).all() and (self.scales > 0.0).all()):
            raise ValueError("action_scales must be three positive finite numbers")
        if not (math.isfinite(decision_dt_s) and decision_dt_s > 0.0):
            raise ValueError(f"decision_dt_s must be > 0, got {decision_dt_s}")
        self.dt_s = float(decision_dt_s)
        self.gains = gains if gains is not None else ReferenceGuidanceGains()
        self._previous_dw_mps: float | None = None

    def reset(self) -> None:
        """Forget the last climb rate (a new episode)."""
        self._previous_dw_mps = None

    def action(self, state: npt.ArrayLike) -> FloatArray:
        """Normalised action (3,) for the raw state (9,)."""
        s = np.asarray(state, dtype=np.float64).reshape(STATE_DIM)
        g = self.gains
        dx, dy, dz, du, dv, dw = (float(x) for x in s[:6])
        heave = 0.0 if self._previous_dw_mps is None else (dw - self._previous_dw_mps) / self.dt_s
        self._previous_dw_mps = dw
        vy_star = float(
            np.clip(-g.lateral_gain_per_s * dy, -g.lateral_speed_max_mps, g.lateral_speed_max_mps)
        )
        psi_dot = g.lateral_velocity_gain_per_s * (dv - vy_star) / g.airspeed_mps
        vz_star = float(
            np.clip(
                -g.vertical_gain_per_s * (dz + g.approach_below_m),
                -g.vertical_speed_max_mps,
                g.vertical_speed_max_mps,
            )
        )
        theta_dot = g.climb_rate_gain_radpm * (vz_star - dw) - g.climb_accel_gain_rad_s_pm * heave
        closure = float(
            np.clip(g.closure_gain_per_s * abs(dx), g.closure_min_mps, g.closure_max_mps)
        )
        if abs(dx) < g.align_range_m and max(abs(dy), abs(dz)) > g.align_tol_m:
            closure = g.align_closure_mps
        accel = g.speed_gain_per_s * (closure - du)
        return np.clip(np.array([psi_dot, theta_dot, accel]) / self.scales, -1.0, 1.0)
