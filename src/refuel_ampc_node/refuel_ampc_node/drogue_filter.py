"""Complementary filter of the measured drogue position (for a noisy relative navigation).

The AMPC's drogue predictor works on the drogue's position increments between MPC cycles, and
its coordinated-bank reference on their second differences, so white position noise reaches
the reference amplified: unfiltered, the ``modest`` relative navigation (2 cm, 5 cm/s, one
period late) left the shipped loop docking 0 of 100 runs, and 2 cm of position noise alone 1 of
10, while 5 cm/s of velocity noise alone still docked 8 of 10 (experiments/ampc/README.md,
"Sensing"). So the position is carried with the measured velocity from tick to tick and
pulled towards each measurement by a gain alpha (W. T. Higgins, "A comparison of complementary
and Kalman filtering", IEEE Trans. Aerosp. Electron. Syst. 11(3), 1975):

    p_pred = p_hat(k-1) + (t_k - t_{k-1}) (v(k) + v(k-1)) / 2,
    p_hat(k) = p_pred + alpha (p_meas(k) - p_pred).

alpha = 1 passes the measurement through (the truth needs no filter); a smaller alpha trades
position noise for the integrated velocity noise. The shipped 0.02 (a time constant of about
1 s at 50 Hz) was chosen on tuning seeds 1000-1049 under ``modest``: alpha 0.2, 0.1, 0.05, 0.03,
0.02 and 0.01 docked 25, 42, 44, 45, 48 and 48 of 50.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


class DrogueFilter:
    """``DrogueFilter(gain)``, 0 < gain <= 1; :meth:`update` per tick, :meth:`reset` per run."""

    def __init__(self, gain: float) -> None:
        if not (math.isfinite(gain) and 0.0 < gain <= 1.0):
            raise ValueError(f"drogue filter gain must be in (0, 1], got {gain!r}")
        self.gain = gain
        self._t_s: float | None = None
        self._pos: FloatArray = np.zeros(3)
        self._vel: FloatArray = np.zeros(3)

    def reset(self) -> None:
        """Forget the state: the next update starts at its measurement."""
        self._t_s = None

    def update(self, t_s: float, pos_m: FloatArray, vel_mps: FloatArray) -> FloatArray:
        """The filtered position (3,) [m] after the finite measurement ``pos_m`` (3,) [m] and
        velocity ``vel_mps`` (3,) [m/s] at ``t_s`` [s] (a time not after the last restarts)."""
        pos = np.asarray(pos_m, dtype=float)
        vel = np.asarray(vel_mps, dtype=float)
        if self.gain == 1.0 or self._t_s is None or not t_s > self._t_s:
            self._t_s, self._pos, self._vel = float(t_s), pos.copy(), vel.copy()
            return pos
        predicted = self._pos + (t_s - self._t_s) * 0.5 * (vel + self._vel)
        self._pos = predicted + self.gain * (pos - predicted)
        self._t_s, self._vel = float(t_s), vel.copy()
        return self._pos.copy()
