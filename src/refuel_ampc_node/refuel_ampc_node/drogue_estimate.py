"""The AMPC's drogue estimate for another controller (the fair-baseline comparison).

What the AMPC knows of the drogue beyond the measurement is its drogue filter (a complementary
filter of a *measured* position, :mod:`refuel_ampc_node.drogue_filter`; the truth passes as it
is) and its drogue predictor over the horizon (:func:`refuel_ampc_node.controller.
make_drogue_predictor`, the shipped one ``wind_arx``). :class:`AmpcDrogueEstimate` runs exactly
those, built from the same :class:`~refuel_ampc_node.params.AmpcParams` the AMPC flies, and
answers with the drogue's position predicted ``lead_s`` ahead, so a baseline can track it
(``refuel_baseline_node.drogue_estimate``, ``drogue_estimate: filtered_predicted``).

The velocity of the estimate is the drogue's own (as seen), not the predicted one: the
prediction is renewed every MPC period, and its velocity jumps between renewals drove the
baselines' derivative terms into divergence (the PID's aileron requests passed 3 rad on tuning
seeds 1000-1003 at a 0.2 s lead; with the drogue's own velocity none diverged). The position at
the lead already carries the anticipation.

As in the AMPC, the predictor sees the drogue once per MPC period ``dt_s`` (from the reset on),
relative to a nominal station that moves at ``station_velocity_ned_mps`` from where the drogue
was at reset, in the tanker frame; between periods the estimate is the latest filtered drogue
plus the prediction's displacement from that tick's time to ``lead_s`` later (linear between the
predictor's steps).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import numpy.typing as npt
from refuel_core.frames import ned_to_tanker, tanker_to_ned
from refuel_core.records import AircraftState, DrogueState

from refuel_ampc_node.controller import TIME_EPS_S, make_drogue_predictor
from refuel_ampc_node.drogue_filter import DrogueFilter
from refuel_ampc_node.params import AmpcParams
from refuel_ampc_node.wind_predictor import WindArxDroguePredictor

FloatArray = npt.NDArray[np.float64]


class AmpcDrogueEstimate:
    """``AmpcDrogueEstimate(params, station_velocity_ned_mps (3,) [m/s], lead_s [s])``.

    ``lead_s`` must lie in [0, np_steps dt_s] (the predictor's horizon); ValueError otherwise.
    Offers ``reset(receiver, drogue)`` and ``estimate(receiver, drogue) -> DrogueState``.
    """

    def __init__(self, params: AmpcParams, station_velocity_ned_mps: npt.ArrayLike,
                 lead_s: float) -> None:
        horizon_s = params.np_steps * params.dt_s
        if not 0.0 <= lead_s <= horizon_s + TIME_EPS_S:
            raise ValueError(f"lead_s must be in [0, {horizon_s}] s (the AMPC's horizon), "
                             f"got {lead_s!r}")
        self.params = params
        self.lead_s = float(lead_s)
        self.station_velocity_ned_mps = np.asarray(station_velocity_ned_mps, dtype=float)
        self.predictor = make_drogue_predictor(params)
        self.filter = DrogueFilter(params.drogue_filter_gain)
        #: Look-ahead times of the predictor's steps, 0 first (Np + 1,) [s].
        self._times_s: FloatArray = params.dt_s * np.arange(params.np_steps + 1, dtype=float)
        self._anchor_ned_m = np.zeros(3)
        self._t0_s = 0.0
        self._t_next_s = 0.0
        self._t_cycle_s = 0.0
        #: Predicted displacement (Np + 1, 3) [m] relative to the station, tanker frame, from
        #: the last cycle on (row 0: now).
        self._disp = np.zeros((params.np_steps + 1, 3))

    def _relative(self, pos_ned_m: FloatArray, vel_ned_mps: FloatArray,
                  t_s: float) -> tuple[FloatArray, FloatArray]:
        track = self.params.tanker_track_rad
        station = self._anchor_ned_m + self.station_velocity_ned_mps * (t_s - self._t0_s)
        return (ned_to_tanker(pos_ned_m - station, track),
                ned_to_tanker(vel_ned_mps - self.station_velocity_ned_mps, track))

    def reset(self, receiver: AircraftState, drogue: DrogueState) -> None:
        """Start from these states: the station at the drogue, filter and predictor cleared."""
        self._t0_s = float(drogue.t_s)
        self._anchor_ned_m = np.asarray(drogue.pos_ned_m, dtype=float).copy()
        self._t_next_s = self._t0_s
        self._t_cycle_s = self._t0_s
        self.filter.reset()
        _, vel = self._relative(drogue.pos_ned_m, drogue.vel_ned_mps, self._t0_s)
        self.predictor.reset(vel)
        self._disp[:] = 0.0

    def _filtered(self, drogue: DrogueState) -> DrogueState:
        if not self.params.drogue_measured:
            return drogue
        pos = self.filter.update(drogue.t_s, drogue.pos_ned_m, drogue.vel_ned_mps)
        return replace(drogue, pos_ned_m=pos,
                       hose_points_ned_m=drogue.hose_points_ned_m + (pos - drogue.pos_ned_m))

    def _cycle(self, receiver: AircraftState, pos: FloatArray, vel: FloatArray,
               t_s: float) -> None:
        self.predictor.observe(pos, vel)
        if isinstance(self.predictor, WindArxDroguePredictor):
            self.predictor.observe_wind(ned_to_tanker(receiver.wind_ned_mps,
                                                      self.params.tanker_track_rad))
        ahead, _ = self.predictor.predict(pos, self._times_s[1:])
        self._disp[0] = 0.0
        self._disp[1:] = ahead - pos
        self._t_cycle_s = t_s
        self._t_next_s += self.params.dt_s
        while self._t_next_s <= t_s + TIME_EPS_S:
            self._t_next_s += self.params.dt_s

    def estimate(self, receiver: AircraftState, drogue: DrogueState) -> DrogueState:
        """The (filtered) drogue moved to where the predictor expects it ``lead_s`` from now,
        with its own velocity (module docstring); the hose points move with it."""
        seen = self._filtered(drogue)
        t = float(seen.t_s)
        pos, vel = self._relative(seen.pos_ned_m, seen.vel_ned_mps, t)
        if t >= self._t_next_s - TIME_EPS_S:
            self._cycle(receiver, pos, vel, t)
        since = max(t - self._t_cycle_s, 0.0)
        times = self._times_s
        at_now = np.array([np.interp(since, times, self._disp[:, i]) for i in range(3)])
        at_lead = np.array([np.interp(since + self.lead_s, times, self._disp[:, i])
                            for i in range(3)])
        shift_ned = tanker_to_ned(at_lead - at_now, self.params.tanker_track_rad)
        return replace(seen, pos_ned_m=seen.pos_ned_m + shift_ned,
                       hose_points_ned_m=seen.hose_points_ned_m + shift_ned)


__all__ = ["AmpcDrogueEstimate"]
