"""The AMPC handed the drogue's true future: a diagnostic bound, never the shipped controller.

:class:`ClairvoyantPredictor` answers the controller's drogue predictor calls with the recorded
trajectory (:mod:`experiments.ampc.drogue_record`) over the horizon, relative to the nominal
station; :class:`DiagnosticController` is the shipped :class:`AmpcController` with a swappable
predictor that logs its 1 s-ahead predictions, so predictor error and tracking lag can be told
apart.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.params import AmpcParams
from refuel_core.frames import ned_to_tanker
from refuel_core.records import AircraftState, DrogueState

from experiments.ampc.drogue_record import DrogueRecord

FloatArray = npt.NDArray[np.float64]

#: Look-ahead at which the predictor's error is logged [s] (half the 2 s horizon).
PREDICTION_CHECK_S = 1.0


class ClairvoyantPredictor:
    """The true future drogue over the horizon (diagnostic only; needs the recorded run)."""

    def __init__(self, record: DrogueRecord, controller: AmpcController) -> None:
        self.record = record
        self.controller = controller
        self.t_now_s = 0.0

    def reset(self, vel_rel_m: FloatArray) -> None:
        """Nothing to forget."""

    def observe(self, pos_rel_m: FloatArray, vel_rel_mps: FloatArray) -> None:
        """Nothing to learn."""

    def predict(self, pos_rel_m: FloatArray,
                horizon_s: FloatArray) -> tuple[FloatArray, FloatArray]:
        """True positions [m] and velocities [m/s] (H, 3) relative to p_nom, tanker frame."""
        c = self.controller
        times = self.t_now_s + np.asarray(horizon_s, dtype=float)
        pos, vel = self.record.at(times)
        p_nom = np.array([c.nominal_station_ned_m(float(t)) for t in times])
        v_nom = c.model.operating_point.v_nom_ned_mps
        track = c.params.tanker_track_rad
        return ned_to_tanker(pos - p_nom, track), ned_to_tanker(vel - v_nom, track)


class DiagnosticController(AmpcController):
    """The AMPC with a swappable predictor, logging its 1 s-ahead predictions."""

    def __init__(self, params: AmpcParams, record: DrogueRecord | None) -> None:
        super().__init__(params)
        self.clairvoyant = record is not None
        if record is not None:
            self.predictor = ClairvoyantPredictor(record, self)  # type: ignore[assignment]
        #: (time [s], predicted drogue position relative to p_nom at that time (3,) [m]).
        self.pred_log: list[tuple[float, FloatArray]] = []

    def _cycle_update(self, receiver: AircraftState, drogue: DrogueState, t: float) -> None:
        if isinstance(self.predictor, ClairvoyantPredictor):
            self.predictor.t_now_s = t
        super()._cycle_update(receiver, drogue, t)
        d_pos, _ = self._drogue_relative(drogue, t)
        # The predictors answer for the horizon dt, 2 dt, ... (Np steps): take the check step.
        step = round(PREDICTION_CHECK_S / self.params.dt_s) - 1
        pos, _ = self.predictor.predict(d_pos, self._horizon_s)
        self.pred_log.append((t + PREDICTION_CHECK_S, pos[step]))
