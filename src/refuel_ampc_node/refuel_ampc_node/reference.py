"""The reference over the horizon: a drogue predictor plus the planned closure profile.

Positions here are in the tanker frame (X forward, Y left, Z up; :func:`refuel_core.frames.
ned_to_tanker`) relative to the *nominal station* p_nom(t) = p_anchor + V_nom (t - t0), a point
that moves with the receiver's trimmed ground velocity V_nom from where the drogue was at reset.
Measuring the MPC's position states from p_nom (not from the moving drogue) keeps the paper's
model x(k+1) = A x(k) + B u(k) + B_d d_hat(k) free of exogenous terms: the drogue's motion lives
only in the reference, so the incremental observer estimates model error and wind, not the
drogue's whipping (which it would otherwise low-pass and double count).

Drogue predictors (stated, DESIGN §4 "from a stated drogue predictor"):

* :class:`DroguePredictor` (``velocity``): the drogue's velocity relative to p_nom is low-passed
  with time constant ``filter_tau_s`` (first order, exact discretisation), and the future
  position is extrapolated with that velocity decaying with time constant ``decay_s``:

      d(t_k + s) = d(t_k) + v_f decay_s (1 - exp(-s / decay_s)),
      v(t_k + s) = v_f exp(-s / decay_s)

  ``decay_s`` -> infinity is constant-velocity extrapolation; a finite value bounds the
  extrapolation of an oscillating drogue to v_f * decay_s.
* :class:`HoldDroguePredictor` (``hold``): no prediction, the drogue held where it is seen
  (the ablation without a predictor; the paper states no drogue model).
* :class:`ArDroguePredictor` (``ar``): per tanker axis, an autoregressive model
  d(k) = sum_{j=1..p} a_j d(k-j) + c of the drogue position sampled once per MPC cycle, fitted
  online by recursive least squares with exponential forgetting (Ljung, *System
  Identification*, 2nd ed., §11.2), iterated Np steps ahead; velocities are the differences of
  the predicted positions. An AR model represents the hose's lightly damped pendulum modes, which
  a velocity extrapolation cannot: on recorded paper-scenario drogue trajectories (wake +
  sigma_w = 3 m/s, 6 seeds x 60 s at 10 Hz) the RMS error of the predicted lateral position is
  0.07 / 0.29 / 0.78 m at 0.5 / 1 / 2 s ahead for AR(4) with forgetting 0.99, against
  0.26 / 0.63 / 1.32 m for the velocity predictor (tau 0.3 s, decay 1 s) and 0.40 / 0.75 / 1.18 m
  for holding the current position; vertical 0.14 / 0.48 / 0.74 m against 0.49 / 1.10 / 1.69 m.
  Until ``2 p + 2`` samples have been seen, or when a prediction is not finite or leaves the
  plausible range (``max_excursion_m`` from the current position), it answers with the
  velocity predictor instead.

* :class:`IncrementArDroguePredictor` (``increment_ar``, the parameter class's default; the
  shipped YAML uses ``wind_arx``, :mod:`refuel_ampc_node.wind_predictor`): per tanker axis, a
  *fixed* autoregressive model of the drogue's position increments sampled once per MPC cycle,
  Delta d(k+1) = sum_{j=1..p} b_j Delta d(k+1-j), identified offline by least squares on drogue
  trajectories of tuning seeds (>= 1000) of the paper scenario (the study
  ``python -m experiments.ampc.identify_drogue``; coefficients in config/ampc_node.yaml). Modelling
  increments imposes the unit root of a position, so the prediction does not depend on where
  the position is measured from. Prediction is one matrix product per axis with precomputed
  companion-matrix powers. Measured on 8 held-out tuning seeds (1008-1015, 10 Hz), order 7:
  RMS error of the lateral position 0.06 / 0.26 / 0.74 m at 0.5 / 1 / 2 s ahead, vertical
  0.13 / 0.49 / 0.90 m; in the closed loop the online AR-RLS above, restarted at every
  handover, reached only 0.80 m (lateral) and 0.86 m (vertical) at 1 s (seeds 1000-1007,
  ``python -m experiments.ampc.diagnose``) because its fit starts from nothing at the handover.
  The best linear predictor found offline (a direct least-squares fit per horizon on 30 past
  positions) is 0.20 / 0.38 m at 1 s: the rest is turbulence that no predictor of the drogue
  alone can know.

Closure profile (DESIGN §5 window 0.5..1.5 m/s): the probe tip's X relative to the drogue starts
where it is at reset, x0 (about -10 m at handover), and advances at a closure speed that ramps
from the measured initial closure speed (clipped to 0..V_c) to V_c at ``accel_mps2``, then holds
V_c through the capture plane (:class:`ClosureProfile`). :class:`ClosurePlanner` adds a gate:
inside a window of X before the capture plane (the shipped config: 6 m to 3.2 m behind the
drogue, just outside the mode switch's 3 m guard range, where a radial error above 2 m means
breakaway) the plan stops advancing while the probe's radial (Y/Z) error exceeds a gate radius,
and resumes at the same acceleration once it is aligned; behind and after the window it always
advances, so the last metres are flown at the closure speed. Y and Z are referenced to the drogue
(zero offset). An optional wave-off (:class:`WaveOff`, a go-around as a receiver pilot flies it
when the basket moves off the probe in the last metres) turns the plan back when the radial error
exceeds a wave-off radius within a wave-off range of the plane: it backs off to a stand-off
distance and approaches again through the gate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

# Moved to refuel_core (shared with the baselines and the metrics); re-exported here.
from refuel_core.closure import ClosureProfile as ClosureProfile

FloatArray = npt.NDArray[np.float64]


#: Closure speed below which the wave-off's look-ahead takes the probe as barely closing [m/s]
#: (bounds the time to go; the look-ahead itself is capped by WaveOff.lookahead_s).
MIN_SPEED_MPS = 0.1


@dataclass(frozen=True)
class WaveOff:
    """When the closure plan turns back (a go-around in the last metres, see module docstring).

    ``range_m``: within this distance behind the drogue [m] a radial error above ``radius_m``
    [m] starts a wave-off; the plan then turns at ``accel_mps2`` [m/s^2] (the closure ramp's
    acceleration would carry it a metre on), backs off at ``speed_mps`` [m/s] to ``back_to_m``
    behind the drogue [m] (> range_m) and resumes from there, through the gate again.

    ``lookahead_s`` [s] judges the radial error where it is heading rather than where it is:
    the error now plus its growth rate over the last cycle (never a shrinking one) times the
    time the probe still needs to the drogue at the planned closure, at most ``lookahead_s``
    (0: the error now)."""

    range_m: float
    radius_m: float
    back_to_m: float
    speed_mps: float
    accel_mps2: float
    lookahead_s: float = 0.0

    def __post_init__(self) -> None:
        if not (self.range_m > 0.0 and self.radius_m > 0.0 and self.speed_mps > 0.0
                and self.accel_mps2 > 0.0 and math.isfinite(self.accel_mps2)
                and self.back_to_m > self.range_m and math.isfinite(self.back_to_m)
                and math.isfinite(self.lookahead_s) and self.lookahead_s >= 0.0):
            raise ValueError(f"wave-off needs positive range, radius, speed and acceleration "
                             f"and a finite back_to_m > range_m, got {self!r}")


class ClosurePlanner:
    """Gated X plan (see module docstring); the plan's history answers :meth:`position_m`.

    ``gate_window_m`` = (start, end) distances behind the drogue [m], start > end >= 0;
    ``gate_radius_m`` the radial error above which the plan holds inside that window;
    ``wave_off`` (None: never) when the plan turns back in the last metres.
    """

    def __init__(self, closure_speed_mps: float, accel_mps2: float,
                 gate_window_m: tuple[float, float], gate_radius_m: float,
                 wave_off: WaveOff | None = None) -> None:
        if not (closure_speed_mps > 0.0 and accel_mps2 > 0.0):
            raise ValueError("closure_speed_mps and accel_mps2 must be positive")
        start, end = gate_window_m
        if not (math.isfinite(start) and math.isfinite(end) and start >= end >= 0.0):
            raise ValueError(f"gate window must be (start, end) with start >= end >= 0, got "
                             f"{gate_window_m!r}")
        if not (math.isfinite(gate_radius_m) and gate_radius_m > 0.0):
            raise ValueError("gate_radius_m must be positive")
        self.closure_speed_mps = closure_speed_mps
        self.accel_mps2 = accel_mps2
        self.gate_window_m = (float(start), float(end))
        self.gate_radius_m = gate_radius_m
        self.wave_off = wave_off
        self._t: list[float] = []
        self._x: list[float] = []
        self._v = 0.0
        self._target = closure_speed_mps
        self.holding = False
        self.waving_off = False
        #: Wave-offs started since the last reset.
        self.wave_offs = 0
        self._radial_m = math.nan

    def reset(self, t0_s: float, x0_m: float, v0_mps: float) -> None:
        """Start the plan at X = x0 [m] and speed v0 (clipped to 0..V_c) at t0 [s]."""
        self._t = [float(t0_s)]
        self._x = [float(x0_m)]
        self._v = min(max(float(v0_mps), 0.0), self.closure_speed_mps)
        self._target = self.closure_speed_mps
        self.holding = False
        self.waving_off = False
        self.wave_offs = 0
        self._radial_m = math.nan

    def _target_speed(self, x_m: float, radial_error_m: float, x_probe_m: float,
                      dt_s: float) -> float:
        wave = self.wave_off
        if wave is not None:
            heading_m = radial_error_m
            if wave.lookahead_s > 0.0 and math.isfinite(self._radial_m):
                growth_mps = max(0.0, (radial_error_m - self._radial_m) / dt_s)
                t_go_s = min(wave.lookahead_s, max(-x_probe_m, 0.0) / max(self._v, MIN_SPEED_MPS))
                heading_m = radial_error_m + growth_mps * t_go_s
            self._radial_m = radial_error_m
            # Where the probe is, not the plan (the probe lags the plan by up to a metre).
            if self.waving_off and x_probe_m <= -wave.back_to_m:
                self.waving_off = False
            elif (not self.waving_off and x_probe_m >= -wave.range_m
                  and heading_m > wave.radius_m):
                self.waving_off = True
                self.wave_offs += 1
            if self.waving_off:
                self.holding = False
                return -wave.speed_mps
        start, end = self.gate_window_m
        in_gate = -start <= x_m <= -end
        self.holding = in_gate and radial_error_m > self.gate_radius_m
        return 0.0 if self.holding else self.closure_speed_mps

    def _profile(self, x0: float, v0: float, target: float,
                 tau: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Exact X and X rate after times ``tau`` (>= 0) of accelerating at ``accel_mps2`` (the
        wave-off's while one is under way) from v0 towards ``target`` and holding it (closed
        form, any array shape)."""
        accel = (self.wave_off.accel_mps2 if self.waving_off and self.wave_off is not None
                 else self.accel_mps2)
        gap = target - v0
        sign = 1.0 if gap >= 0.0 else -1.0
        t_ramp = abs(gap) / accel
        t1 = np.minimum(tau, t_ramp)
        v = v0 + sign * accel * t1
        x = x0 + v0 * t1 + 0.5 * sign * accel * t1**2 + target * (tau - t1)
        return x, v

    def update(self, t_s: float, radial_error_m: float,
               x_probe_m: float | None = None) -> None:
        """Advance the plan to ``t_s`` [s] given the current radial (Y/Z) error [m] and the
        probe's measured X relative to the drogue [m] (negative behind it; None: the plan's X),
        which decides the wave-off."""
        dt = t_s - self._t[-1]
        if dt <= 0.0:
            return
        x = self._x[-1]
        probe = x if x_probe_m is None or not math.isfinite(x_probe_m) else float(x_probe_m)
        target = self._target_speed(x, radial_error_m if math.isfinite(radial_error_m)
                                    else math.inf, probe, dt)
        self._target = target
        x_new, v_new = self._profile(x, self._v, target, np.array(dt))
        self._v = float(v_new)
        self._t.append(float(t_s))
        self._x.append(float(x_new))

    @property
    def speed_mps(self) -> float:
        """Planned closure speed now [m/s]."""
        return self._v

    def horizon(self, t_s: float, times_s: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Planned X [m] and X rate [m/s] at future ``times_s`` (H,), the current target speed
        held (a holding plan stays where it is, a wave-off keeps backing off)."""
        target = self._target
        tau = np.maximum(np.asarray(times_s, dtype=float) - t_s, 0.0)
        return self._profile(self._x[-1], self._v, target, tau)

    @property
    def position_now_m(self) -> float:
        """The plan's X at the last update [m]."""
        return self._x[-1]

    def position_m(self, t_s: FloatArray) -> FloatArray:
        """The plan's X at past times ``t_s`` (any shape) [m], linear between cycles."""
        return np.interp(np.asarray(t_s, dtype=float), self._t, self._x)


class DroguePredictor:
    """Low-pass velocity filter and decaying-velocity extrapolation of the drogue (see module)."""

    def __init__(self, filter_tau_s: float, decay_s: float, dt_s: float) -> None:
        if not (math.isfinite(filter_tau_s) and filter_tau_s > 0.0):
            raise ValueError(f"drogue filter_tau_s must be positive, got {filter_tau_s!r}")
        if not (decay_s > 0.0) or math.isnan(decay_s):
            raise ValueError(f"drogue decay_s must be positive (inf allowed), got {decay_s!r}")
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be positive, got {dt_s!r}")
        self.filter_tau_s = filter_tau_s
        self.decay_s = decay_s
        self.dt_s = dt_s
        # Exact discretisation of the first-order low-pass for a held input.
        self._alpha = math.exp(-dt_s / filter_tau_s)
        self._vel: FloatArray | None = None

    def reset(self, vel_rel_m: FloatArray) -> None:
        """Start the filter at ``vel_rel_m`` (3,) [m/s]."""
        self._vel = np.asarray(vel_rel_m, dtype=float).copy()

    @property
    def velocity_mps(self) -> FloatArray:
        """Filtered relative velocity (3,) [m/s] (zeros before the first update)."""
        return np.zeros(3) if self._vel is None else self._vel.copy()

    def update(self, vel_rel_mps: FloatArray) -> FloatArray:
        """Feed one finite measurement (3,) [m/s]; returns the filtered velocity."""
        if self._vel is None:
            self._vel = np.asarray(vel_rel_mps, dtype=float).copy()
        else:
            self._vel = self._alpha * self._vel + (1.0 - self._alpha) * vel_rel_mps
        return self._vel.copy()

    def observe(self, pos_rel_m: FloatArray, vel_rel_mps: FloatArray) -> None:
        """Feed one finite sample: position (3,) [m] and velocity (3,) [m/s]."""
        self.update(vel_rel_mps)

    def predict(
        self, pos_rel_m: FloatArray, horizon_s: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Predicted positions and velocities (H, 3) at look-ahead times ``horizon_s`` (H,) [s]
        from the current relative position ``pos_rel_m`` (3,)."""
        v = self.velocity_mps
        s = np.asarray(horizon_s, dtype=float)[:, None]
        if math.isinf(self.decay_s):
            return pos_rel_m + v * s, np.broadcast_to(v, (s.shape[0], 3)).copy()
        decay = np.exp(-s / self.decay_s)
        return pos_rel_m + v * self.decay_s * (1.0 - decay), v * decay


class HoldDroguePredictor:
    """No prediction (``hold``): over the whole horizon the drogue stays where it is seen now,
    at rest relative to the nominal station (the ablation without a drogue predictor)."""

    def reset(self, vel_rel_m: FloatArray) -> None:
        """Nothing to forget."""

    def observe(self, pos_rel_m: FloatArray, vel_rel_mps: FloatArray) -> None:
        """Nothing to learn."""

    def predict(
        self, pos_rel_m: FloatArray, horizon_s: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Positions (H, 3) all equal to ``pos_rel_m`` (3,) [m] and zero velocities (H, 3)."""
        h = len(np.asarray(horizon_s))
        pos = np.tile(np.asarray(pos_rel_m, dtype=float), (h, 1))
        return pos, np.zeros((h, 3))


#: Initial RLS covariance scale: a weak prior (large compared with the squared regressors, which
#: are drogue positions of order 1 m), so the first samples dominate the fit.
RLS_INITIAL_COVARIANCE = 1e3


class ArDroguePredictor:
    """Online AR(p) drogue predictor with a velocity-predictor fallback (see module docstring).

    ``order`` p >= 1, ``forgetting`` in (0, 1], ``dt_s`` the sampling period (one MPC cycle),
    ``max_excursion_m`` the largest believable predicted displacement over the horizon.
    """

    def __init__(self, order: int, forgetting: float, dt_s: float, max_excursion_m: float,
                 fallback: DroguePredictor) -> None:
        if order < 1:
            raise ValueError(f"AR order must be >= 1, got {order}")
        if not (math.isfinite(forgetting) and 0.0 < forgetting <= 1.0):
            raise ValueError(f"RLS forgetting factor must be in (0, 1], got {forgetting!r}")
        if not (math.isfinite(max_excursion_m) and max_excursion_m > 0.0):
            raise ValueError("max_excursion_m must be positive")
        self.order = order
        self.forgetting = forgetting
        self.dt_s = dt_s
        self.max_excursion_m = max_excursion_m
        self.fallback = fallback
        self._history: list[FloatArray] = []
        self._cov = np.zeros((3, order + 1, order + 1))
        self._theta = np.zeros((3, order + 1))
        self.samples = 0
        self.fallback_predictions = 0
        self.reset(np.zeros(3))

    def reset(self, vel_rel_m: FloatArray) -> None:
        """Forget the fit and the history; the fallback restarts at ``vel_rel_m`` (3,)."""
        p = self.order
        self._history = []
        self._cov = np.broadcast_to(np.eye(p + 1) * RLS_INITIAL_COVARIANCE,
                                    (3, p + 1, p + 1)).copy()
        # Start from "the drogue stays where it is": a_1 = 1, others 0.
        self._theta = np.zeros((3, p + 1))
        self._theta[:, 0] = 1.0
        self.samples = 0
        self.fallback_predictions = 0
        self.fallback.reset(vel_rel_m)

    @property
    def coefficients(self) -> FloatArray:
        """Current AR coefficients (3, p + 1): [a_1..a_p, c] per axis."""
        return self._theta.copy()

    def observe(self, pos_rel_m: FloatArray, vel_rel_mps: FloatArray) -> None:
        """Feed one finite sample (position (3,) [m], velocity (3,) [m/s]) and update the fit."""
        self.fallback.update(vel_rel_mps)
        p = self.order
        if len(self._history) >= p:
            phi = np.concatenate([np.array(self._history[-1:-p - 1:-1]), np.ones((1, 3))]).T
            lam = self.forgetting
            # One RLS step per axis, vectorised over the three axes: phi (3, p + 1).
            p_phi = np.einsum("aij,aj->ai", self._cov, phi)
            gain = p_phi / (lam + np.einsum("ai,ai->a", phi, p_phi))[:, None]
            err = pos_rel_m - np.einsum("ai,ai->a", phi, self._theta)
            theta = self._theta + gain * err[:, None]
            cov = (self._cov - np.einsum("ai,aj->aij", gain, p_phi)) / lam
            if np.all(np.isfinite(theta)) and np.all(np.isfinite(cov)):
                self._theta, self._cov = theta, 0.5 * (cov + cov.transpose(0, 2, 1))
        self._history.append(np.asarray(pos_rel_m, dtype=float).copy())
        if len(self._history) > p:
            self._history.pop(0)
        self.samples += 1

    def predict(
        self, pos_rel_m: FloatArray, horizon_s: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Predicted positions and velocities (H, 3) at ``horizon_s`` (H,) = dt, 2 dt, ... [s]."""
        p = self.order
        n_h = len(horizon_s)
        if self.samples < 2 * p + 2 or len(self._history) < p:
            self.fallback_predictions += 1
            return self.fallback.predict(pos_rel_m, horizon_s)
        # buf[:, j] holds d(k - p + 1 + j): the p known samples, then the predictions.
        buf = np.empty((3, p + n_h))
        buf[:, :p] = np.array(self._history).T
        a_rev = self._theta[:, p - 1::-1] if p > 1 else self._theta[:, :1]  # a_p .. a_1
        c = self._theta[:, p]
        with np.errstate(all="ignore"):
            for h in range(n_h):
                buf[:, p + h] = np.einsum("ij,ij->i", a_rev, buf[:, h:h + p]) + c
        pos = buf[:, p:].T
        if not (np.all(np.isfinite(pos))
                and np.max(np.abs(pos - pos_rel_m)) <= self.max_excursion_m):
            self.fallback_predictions += 1
            return self.fallback.predict(pos_rel_m, horizon_s)
        vel = np.diff(np.vstack([pos_rel_m, pos]), axis=0) / self.dt_s
        return pos, vel


class IncrementArDroguePredictor:
    """Fixed AR model of the drogue's position increments per tanker axis (see module docstring).

    ``coefficients`` (3, p) [b_1..b_p] per axis X, Y, Z; ``dt_s`` the sampling period (one MPC
    cycle) [s]; ``horizon_steps`` Np; ``max_excursion_m`` the largest believable predicted
    displacement [m]; ``fallback`` answers until p + 1 samples have been seen.
    """

    def __init__(self, coefficients: FloatArray, dt_s: float, horizon_steps: int,
                 max_excursion_m: float, fallback: DroguePredictor) -> None:
        b = np.asarray(coefficients, dtype=float)
        if b.ndim != 2 or b.shape[0] != 3 or b.shape[1] < 1 or not np.all(np.isfinite(b)):
            raise ValueError(f"increment AR coefficients must be finite (3, p), got {b.shape}")
        if not (math.isfinite(max_excursion_m) and max_excursion_m > 0.0):
            raise ValueError("max_excursion_m must be positive")
        if horizon_steps < 1:
            raise ValueError("horizon_steps must be >= 1")
        self.order = b.shape[1]
        self.dt_s = dt_s
        self.max_excursion_m = max_excursion_m
        self.fallback = fallback
        self.horizon_steps = horizon_steps
        # gain[a, h, j]: displacement d(k+h+1) - d(k) per increment Delta d(k-j), from the powers
        # of the companion matrix F (first row b, ones on the subdiagonal).
        p = self.order
        gain = np.zeros((3, horizon_steps, p))
        step_gain = np.zeros((3, horizon_steps, p))
        for a in range(3):
            f = np.zeros((p, p))
            f[0] = b[a]
            f[1:, :-1] = np.eye(p - 1)
            power = np.eye(p)
            for h in range(horizon_steps):
                power = f @ power
                step_gain[a, h] = power[0]
            gain[a] = np.cumsum(step_gain[a], axis=0)
        self._gain = gain
        self._step_gain = step_gain
        self._history: list[FloatArray] = []
        self.samples = 0
        self.fallback_predictions = 0

    def reset(self, vel_rel_m: FloatArray) -> None:
        """Forget the history; the fallback restarts at ``vel_rel_m`` (3,) [m/s]."""
        self._history = []
        self.samples = 0
        self.fallback_predictions = 0
        self.fallback.reset(vel_rel_m)

    def observe(self, pos_rel_m: FloatArray, vel_rel_mps: FloatArray) -> None:
        """Feed one finite sample (position (3,) [m], velocity (3,) [m/s])."""
        self.fallback.update(vel_rel_mps)
        self._history.append(np.asarray(pos_rel_m, dtype=float).copy())
        if len(self._history) > self.order + 1:
            self._history.pop(0)
        self.samples += 1

    def predict(
        self, pos_rel_m: FloatArray, horizon_s: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Predicted positions and velocities (H, 3) at ``horizon_s`` (H,) = dt, 2 dt, ... [s]
        from the current position ``pos_rel_m`` (3,) [m] (the last observed sample)."""
        n_h = len(horizon_s)
        if len(self._history) < self.order + 1 or n_h > self.horizon_steps:
            self.fallback_predictions += 1
            return self.fallback.predict(pos_rel_m, horizon_s)
        hist = np.array(self._history)  # (p + 1, 3), oldest first
        inc = np.diff(hist, axis=0)[::-1].T  # (3, p): Delta d(k), Delta d(k-1), ...
        disp = np.einsum("ahj,aj->ha", self._gain[:, :n_h], inc)
        pos = pos_rel_m + disp
        vel = np.einsum("ahj,aj->ha", self._step_gain[:, :n_h], inc) / self.dt_s
        if not (np.all(np.isfinite(pos)) and np.max(np.abs(disp)) <= self.max_excursion_m):
            self.fallback_predictions += 1
            return self.fallback.predict(pos_rel_m, horizon_s)
        return pos, vel
