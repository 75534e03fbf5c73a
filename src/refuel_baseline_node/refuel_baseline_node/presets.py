"""Small scenarios for checking a docking controller quickly (tests, examples).

* :func:`calm_scenario`: no wake, no turbulence, a fixed start offset (station keeping);
* :func:`light_scenario`: the tanker wake plus light Dryden turbulence (MIL-F-8785C probability
  of exceedance 1e-2, about 1.1 m/s at 6000 m), seeded start offsets as the paper's scenario;
* :func:`station_keeping_error_m`: the tracking error of a station-keeping run of the shared
  runner (:func:`refuel_mission.inprocess.run_docking`).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from refuel_core.scenario import ScenarioParams
from refuel_core.trace import RunTrace
from refuel_core.wind.dryden import DrydenParams, TurbulencePreset
from refuel_core.wind.field import WindFieldParams

#: Calm-air start offset of the probe from the drogue (tanker frame X fwd, Y left, Z up) [m]:
#: 6 m behind, 0.5 m left and 0.5 m below, so station keeping has an error to remove.
CALM_START_TANKER_M = (-6.0, 0.5, -0.5)


def calm_scenario(time_limit_s: float = 20.0,
                  start_tanker_m: tuple[float, float, float] = CALM_START_TANKER_M
                  ) -> ScenarioParams:
    """No wake, no turbulence, probe starting at ``start_tanker_m`` from the drogue."""
    return ScenarioParams(
        name="calm", wind=WindFieldParams(wake_enabled=False, turbulence_enabled=False),
        start_spread_tanker_m=(0.0, 0.0, 0.0), docking_start_tanker_m=start_tanker_m,
        time_limit_s=time_limit_s,
    )


def light_scenario(seed: int, time_limit_s: float = 25.0) -> ScenarioParams:
    """Wake + light turbulence, the default docking start (10 m behind) and spread, seeded."""
    wind = WindFieldParams(wake_enabled=True, turbulence_enabled=True,
                           turbulence=DrydenParams(preset=TurbulencePreset.LIGHT))
    return ScenarioParams(name="light", wind=wind, time_limit_s=time_limit_s).with_seed(seed)


def station_keeping_error_m(trace: RunTrace) -> npt.NDArray[np.float64]:
    """Tracking error (T, 3) [m] of a station-keeping run, tanker frame: the probe-drogue offset
    minus its X at the first sample (Y and Z against the drogue itself)."""
    rel = trace.rel_tanker_m
    return np.asarray(rel - np.array([rel[0, 0], 0.0, 0.0]))
