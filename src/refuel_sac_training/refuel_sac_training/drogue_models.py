"""The drogue the environment tracks: the full lumped-mass hose, or a cheap surrogate for training.

Why a surrogate: the full :class:`~refuel_drogue_node.hose_model.HoseDrogue` (20 links, RATTLE)
costs about 0.26 ms per 20 ms tick on these machines, as much as the plant and the tracker
together, and training runs ~10^5-10^6 ticks. The rendezvous starts 50 m away and ends at the
10 m gate, where the drogue's metre-scale motion is a small part of the geometry, so training
uses :class:`SurrogateDrogue` and evaluation (``evaluate.py``) flies the full hose.

Surrogate model (an approximation, stated): the hose sits at its static equilibrium in the
tanker's wake (solved once by the hose model itself, so the mean position is the full model's),
and the drogue is displaced by the turbulence as a towed body that aligns with the local
relative wind: a cross-flow gust w_perp at airspeed V tilts the hose by w_perp / V, so the drogue
at trail length L from the attach point moves by L w_perp / V, reached through a first-order lag
of ``SURROGATE_LAG_S``. The hose points are the equilibrium points displaced in proportion to
their distance along the hose (zero at the attach point).

Speed (issue 19): the surrogate's tick runs the tanker-frame maps and the lag in
:func:`~refuel_sac_training.env_kernels.surrogate_update` (one compiled call instead of about
twenty small NumPy ones); ``SurrogateDrogue(..., compiled=False)`` keeps the interpreted
definition, and ``test/test_env_kernels.py`` compares the two.
"""

from __future__ import annotations

import enum
import math
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt
from refuel_core.frames import ned_to_tanker, tanker_to_ned
from refuel_core.records import AircraftState, DrogueState
from refuel_core.tanker import TankerTrack
from refuel_core.wind import CompositeWind, PrevalidatedWindSource, WindSource
from refuel_core.wind.dryden import DrydenTurbulence
from refuel_core.wind.wake import BurnhamHallockWake
from refuel_drogue_node.hose_model import HoseDrogue
from refuel_drogue_node.hose_params import HoseDrogueParams

from refuel_sac_training import env_kernels

FloatArray = npt.NDArray[np.float64]

#: Time constant of the surrogate drogue's response to a gust [s]: the towed drogue's lateral
#: pendulum mode is of order sqrt(L / g_eff) with the aerodynamic restoring acceleration of
#: ~g over a ~24 m trail, i.e. about 1.5 s (an assumption, checked only by evaluating on the
#: full hose).
SURROGATE_LAG_S = 1.5


class DrogueModelKind(enum.Enum):
    """Which drogue the environment flies."""

    HOSE = "hose"
    SURROGATE = "surrogate"


class DrogueModel(Protocol):
    """What the environment needs from a drogue."""

    def reset(self, t_s: float) -> DrogueState:
        """Start at time ``t_s``; returns the initial state."""
        ...

    def advance(self, t_s: float, receiver: AircraftState) -> DrogueState:
        """Step to ``t_s`` with the receiver's state at ``t_s``; returns the new state."""
        ...


class HoseDrogueModel:
    """The full lumped-mass hose of ``refuel_drogue_node`` (evaluation)."""

    def __init__(
        self, wind: WindSource, tanker: TankerTrack, params: HoseDrogueParams | None = None
    ) -> None:
        self.hose = HoseDrogue(params if params is not None else HoseDrogueParams(), wind, tanker)

    def reset(self, t_s: float) -> DrogueState:
        """Static equilibrium in the wind frozen at ``t_s``."""
        return self.hose.reset(t_s)

    def advance(self, t_s: float, receiver: AircraftState) -> DrogueState:
        """One lockstep tick of the hose (bow wave and contact as its parameters say)."""
        return self.hose.tick(t_s, receiver).state


class SurrogateDrogue:
    """Equilibrium hose plus a lagged gust displacement (module docstring).

    ``equilibrium_offsets_tanker_m`` (N+1, 3): hose points relative to the tanker's reference
    point in the tanker frame, attach point first, drogue last. ``compiled`` (default) ticks
    with :mod:`refuel_sac_training.env_kernels`; False, with the interpreted definition below
    (same numbers, see the module docstring).
    """

    def __init__(
        self,
        equilibrium_offsets_tanker_m: FloatArray,
        tanker: TankerTrack,
        turbulence: WindSource | None,
        lag_s: float = SURROGATE_LAG_S,
        compiled: bool = True,
    ) -> None:
        offsets = np.asarray(equilibrium_offsets_tanker_m, dtype=np.float64)
        if offsets.ndim != 2 or offsets.shape[1] != 3 or offsets.shape[0] < 2:
            raise ValueError("equilibrium_offsets_tanker_m must have shape (N+1, 3), N >= 1")
        if not np.isfinite(offsets).all():
            raise ValueError("equilibrium_offsets_tanker_m must be finite")
        if not (math.isfinite(lag_s) and lag_s > 0.0):
            raise ValueError(f"lag_s must be positive, got {lag_s!r}")
        self.tanker = tanker
        self.turbulence = turbulence
        self.lag_s = float(lag_s)
        self._offsets = offsets
        seg = np.linalg.norm(np.diff(offsets, axis=0), axis=1)
        arc = np.concatenate([[0.0], np.cumsum(seg)])
        self._weights = arc / arc[-1]
        self._trail_m = float(np.linalg.norm(offsets[-1] - offsets[0]))
        self._speed = float(tanker.airspeed_mps)
        self._delta = np.zeros(3)
        self._delta_rate = np.zeros(3)
        self._t = 0.0
        self.compiled = bool(compiled)
        self._consts = env_kernels.surrogate_constants(tanker)
        self._gain = self._trail_m / self._speed
        self._point = np.empty(3)
        self._no_gust = np.zeros(3)
        # (source, its sampler): the prevalidated evaluation when it offers one (the point is
        # checked here), looked up again if ``turbulence`` is replaced.
        self._sampler: tuple[WindSource | None, Any] = (None, None)
        if self.compiled:
            env_kernels.compile_kernels()

    @classmethod
    def from_hose(
        cls,
        wake: BurnhamHallockWake | None,
        tanker: TankerTrack,
        turbulence: WindSource | None,
        params: HoseDrogueParams | None = None,
    ) -> SurrogateDrogue:
        """Equilibrium of the full hose model in the wake alone (steady in the tanker frame)."""
        field = CompositeWind([wake] if wake is not None else [])
        hose = HoseDrogue(params if params is not None else HoseDrogueParams(), field, tanker)
        state = hose.reset(0.0)
        offsets = ned_to_tanker(
            state.hose_points_ned_m - tanker.position_ned_m(0.0), tanker.track_rad
        )
        return cls(offsets, tanker, turbulence)

    def _target(self, t_s: float) -> FloatArray:
        if self.turbulence is None:
            return np.zeros(3)
        drogue = self.tanker.point_ned_m(self._offsets[-1] + self._delta_tanker(), t_s)
        gust = ned_to_tanker(
            self.turbulence.velocity_ned_mps(drogue.reshape(1, 3), t_s)[0], self.tanker.track_rad
        )
        # Cross-flow (Y, Z) gust tilts the hose by w / V: displacement L w / V; no X motion.
        return np.array([0.0, gust[1], gust[2]]) * (self._trail_m / self._speed)

    def _delta_tanker(self) -> FloatArray:
        return self._delta

    def _state(self, t_s: float) -> DrogueState:
        pts_tanker = self._offsets + self._weights[:, None] * self._delta[None, :]
        pts = self.tanker.point_ned_m(pts_tanker, t_s)
        vel = self.tanker.velocity_ned_mps + tanker_to_ned(self._delta_rate, self.tanker.track_rad)
        return DrogueState(
            t_s=t_s, pos_ned_m=pts[-1].copy(), vel_ned_mps=vel, hose_points_ned_m=pts
        )

    def reset(self, t_s: float) -> DrogueState:
        """Start at the equilibrium displaced by the gust at ``t_s`` (no transient)."""
        self._t = float(t_s)
        self._delta = np.zeros(3)
        self._delta = self._target(t_s)
        self._delta_rate = np.zeros(3)
        return self._state(self._t)

    def advance(self, t_s: float, receiver: AircraftState) -> DrogueState:
        """Exact first-order lag over the step towards the gust displacement at ``t_s``."""
        if self.compiled:
            return self._advance_compiled(float(t_s))
        dt = float(t_s) - self._t
        if dt > 0.0:
            target = self._target(t_s)
            blend = 1.0 - math.exp(-dt / self.lag_s)
            new = self._delta + blend * (target - self._delta)
            self._delta_rate = (new - self._delta) / dt
            self._delta = new
            self._t = float(t_s)
        return self._state(self._t)

    def _advance_compiled(self, t_s: float) -> DrogueState:
        """:meth:`advance` on the kernels (the gust sampled by the turbulence source)."""
        dt = t_s - self._t
        gust = self._no_gust
        turbulence = self.turbulence
        if dt > 0.0 and turbulence is not None:
            source, sample = self._sampler
            if source is not turbulence:
                sample = (
                    turbulence.velocity_ned_mps_prevalidated
                    if isinstance(turbulence, PrevalidatedWindSource)
                    else turbulence.velocity_ned_mps
                )
                self._sampler = (turbulence, sample)
            point = self._point
            env_kernels.surrogate_point(t_s, self._offsets[-1], self._delta, self._consts, point)
            if not math.isfinite(point[0] + point[1] + point[2]):
                # The validating evaluation raises for it, as on the interpreted path.
                turbulence.velocity_ned_mps(point.reshape(1, 3), t_s)
            gust = sample(point.reshape(1, 3), t_s)[0]
        pts = np.empty(self._offsets.shape)
        vel = np.empty(3)
        # The lag writes new arrays (records keep theirs).
        delta, rate = self._delta.copy(), self._delta_rate.copy()
        t_state = t_s if dt > 0.0 else self._t
        env_kernels.surrogate_update(
            dt, t_state, gust, turbulence is not None, self._gain, self.lag_s, self._offsets,
            self._weights, delta, rate, self._consts, pts, vel,
        )
        self._delta, self._delta_rate, self._t = delta, rate, t_state
        return DrogueState(t_s=t_state, pos_ned_m=pts[-1].copy(), vel_ned_mps=vel,
                           hose_points_ned_m=pts)


def turbulence_of(field: CompositeWind) -> DrydenTurbulence | None:
    """The field's Dryden source, if any."""
    return field.find_source(DrydenTurbulence)
