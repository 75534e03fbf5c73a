"""The hose-drogue flown alone, without a receiver (:func:`record_drogue`).

With the bow wave off (the paper scenario) the hose-drogue does not depend on the receiver
before contact, so its trajectory for a seed can be flown once without one and then used as
identification data (``identify_drogue``, ``identify_wind_arx``) or handed to the controller as
the true future (``clairvoyant``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from refuel_core.scenario import ScenarioParams
from refuel_drogue_node.drogue_sim import build_hose_drogue
from refuel_drogue_node.hose_params import HoseDrogueParams

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class DrogueRecord:
    """Drogue trajectory flown without a receiver: times (N,) [s], NED position and velocity
    (N, 3) [m, m/s]."""

    t_s: FloatArray
    pos_ned_m: FloatArray
    vel_ned_mps: FloatArray

    def at(self, t_s: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Linear interpolation of position and velocity (len(t), 3) at times ``t_s``."""
        pos = np.column_stack([np.interp(t_s, self.t_s, self.pos_ned_m[:, i]) for i in range(3)])
        vel = np.column_stack([np.interp(t_s, self.t_s, self.vel_ned_mps[:, i])
                               for i in range(3)])
        return pos, vel


def record_drogue(scenario: ScenarioParams, t_end_s: float | None = None) -> DrogueRecord:
    """Fly the scenario's hose-drogue alone at its control period up to ``t_end_s`` [s]
    (default: the scenario's time limit plus 3 s)."""
    hose = build_hose_drogue(scenario, HoseDrogueParams())
    s0 = hose.state()
    end = scenario.time_limit_s + 3.0 if t_end_s is None else t_end_s
    n = int(math.ceil((end - s0.t_s) / scenario.control_period_s)) + 1
    ts, ps, vs = [], [], []
    for k in range(n):
        t = s0.t_s + k * scenario.control_period_s
        st = hose.tick(t).state
        ts.append(st.t_s)
        ps.append(np.asarray(st.pos_ned_m, dtype=float))
        vs.append(np.asarray(st.vel_ned_mps, dtype=float))
    return DrogueRecord(np.array(ts), np.array(ps), np.array(vs))
