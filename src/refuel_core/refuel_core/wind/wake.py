"""The tanker's wake: a descending pair of counter-rotating Burnham-Hallock vortices.

Model (paper §2.1; DESIGN §3):

* Each trailing vortex has the Burnham-Hallock tangential velocity (Burnham & Hallock 1982,
  the paper's eq. in §2.1)::

      V_theta(r) = Gamma0 / (2 pi r) * r^2 / (r^2 + rc^2) = Gamma0 / (2 pi) * r / (r^2 + rc^2)

  which is zero on the axis, peaks at r = rc with Gamma0 / (4 pi rc) and tends to the potential
  vortex Gamma0 / (2 pi r) far away. Defaults Gamma0 = 450 m^2/s, rc = 1.5 m (paper Table 1).
* The cores are b0 = (pi/4) b apart (elliptic loading; Gerz et al. 2002), b = tanker span, one
  behind each half-wing, shed at the wing's height (the wing may sit ``wing_offset_up_m`` above
  the tanker's reference point and ``wing_offset_fwd_m`` ahead of it).
* The pair sinks by mutual induction at w0 = Gamma0 / (2 pi b0) (Gerz et al. 2002, eq. 1). The air
  mass is at rest in NED and the tanker flies at its airspeed V, so the wake at a station d metres
  behind the wing was shed d / V seconds ago and has sunk by w0 d / V there.
* Rotation sense: the tanker frame is X forward, Y left, Z up. For a lifting wing the bound vortex
  points to starboard (-Y), so the port (left, +Y) trailing vortex points forward (+X) and the
  starboard one aft (-X): by the right-hand rule both induce downwash between the cores and upwash
  outboard, inboard sidewash above the pair and outboard sidewash below it.
* The field lies in each cross-flow plane (no axial component) and is that of two infinite,
  straight vortex lines through the local core positions: no Biot-Savart end effects, no decay
  (the docking region is at most a few seconds of wake age, well before decay starts; Gerz et al.
  2002), no meandering by turbulence and no ground effect (6000 m).
* Only behind the wing: the field is multiplied by a C^1 smoothstep onset
  s(d) = 3 u^2 - 2 u^3, u = clip(d / onset_length_m, 0, 1), which is zero ahead of the wing station
  and one from ``onset_length_m`` behind it. This only removes the discontinuity at the wing; it
  is not a roll-up model. A real sheet rolls up over several spans (Spreiter & Sacks 1951), so the
  fully rolled-up pair close behind the wing, as the paper assumes, concentrates the vorticity
  earlier than nature does; lengthen the onset to soften that.

References: D. C. Burnham, J. N. Hallock, "Chicago monostatic acoustic vortex sensing system",
DOT-TSC-FAA-79-18, 1982; T. Gerz, F. Holzaepfel, D. Darracq, "Commercial aircraft wake vortices",
Progress in Aerospace Sciences 38, 2002; J. R. Spreiter, A. H. Sacks, "The rolling up of the
trailing vortex sheet and its effect on the downwash behind wings", J. Aeronaut. Sci. 18, 1951.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from refuel_core.constants import (
    ELLIPTIC_SPAN_RATIO,
    TANKER_SPAN_M,
    WAKE_CIRCULATION_M2PS,
    WAKE_CORE_RADIUS_M,
)
from refuel_core.params import ParameterError, param
from refuel_core.tanker import TankerTrack
from refuel_core.wind import FloatArray, kernels, validate_points_ned_m

#: Index of the port (left, +Y tanker) and starboard (right) core in the arrays returned here.
PORT = 0
STARBOARD = 1

#: Default onset length [m]: a quarter of the 40 m tanker span, short against the docking region
#: (the drogue trails tens of metres behind the wing) and long against the 1.5 m core radius, so
#: the field rises smoothly. A modelling choice, not a roll-up distance (see the module notes).
DEFAULT_ONSET_LENGTH_M = 0.25 * TANKER_SPAN_M


@dataclass(frozen=True)
class WakeParams:
    """Parameters of the tanker's Burnham-Hallock vortex pair (SI units)."""

    circulation_m2ps: float = param(
        WAKE_CIRCULATION_M2PS, "circulation Gamma0 of each vortex [m^2/s] (paper Table 1)", low=0.0
    )
    core_radius_m: float = param(
        WAKE_CORE_RADIUS_M, "Burnham-Hallock core radius rc [m] (paper Table 1)", low=1e-3
    )
    tanker_span_m: float = param(TANKER_SPAN_M, "tanker wing span b [m] (DESIGN §3)", low=1.0)
    spacing_ratio: float = param(
        ELLIPTIC_SPAN_RATIO,
        "core spacing over span b0/b [-] (pi/4 for elliptic loading; Gerz et al. 2002)",
        low=0.05,
        high=1.0,
    )
    wing_offset_fwd_m: float = param(
        0.0, "wing station ahead of the tanker reference point, along its track [m]"
    )
    wing_offset_up_m: float = param(
        0.0, "height of the shed vortices above the tanker reference point [m]"
    )
    onset_length_m: float = param(
        DEFAULT_ONSET_LENGTH_M,
        "length behind the wing over which the wake rises smoothly from 0 to full strength [m]",
        low=1e-3,
    )
    descent_enabled: bool = param(True, "the pair sinks at Gamma0/(2 pi b0) with wake age")

    def __post_init__(self) -> None:
        floats = (
            "circulation_m2ps",
            "core_radius_m",
            "tanker_span_m",
            "spacing_ratio",
            "wing_offset_fwd_m",
            "wing_offset_up_m",
            "onset_length_m",
        )
        for name in floats:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ParameterError(name, f"expected a number, got {value!r}")
            if not math.isfinite(value):
                raise ParameterError(name, f"must be finite, got {value!r}")
        if self.circulation_m2ps < 0.0:
            raise ParameterError("circulation_m2ps", "must be >= 0")
        for name in ("core_radius_m", "tanker_span_m", "onset_length_m"):
            if getattr(self, name) <= 0.0:
                raise ParameterError(name, "must be > 0")
        if not 0.0 < self.spacing_ratio <= 1.0:
            raise ParameterError("spacing_ratio", "must lie in (0, 1]")
        if not isinstance(self.descent_enabled, bool):
            raise ParameterError("descent_enabled", "expected true/false")

    @property
    def core_spacing_m(self) -> float:
        """b0 = spacing_ratio * span [m]."""
        return self.spacing_ratio * self.tanker_span_m

    @property
    def descent_rate_mps(self) -> float:
        """Sink rate of the pair w0 = Gamma0 / (2 pi b0) [m/s] (0 if descent is disabled)."""
        if not self.descent_enabled:
            return 0.0
        return self.circulation_m2ps / (2.0 * math.pi * self.core_spacing_m)


def burnham_hallock_tangential_velocity_mps(
    r_m: npt.ArrayLike,
    circulation_m2ps: float = WAKE_CIRCULATION_M2PS,
    core_radius_m: float = WAKE_CORE_RADIUS_M,
) -> FloatArray:
    """V_theta(r) [m/s] of one Burnham-Hallock vortex at radii ``r_m`` (any shape, >= 0) [m].

    Written as Gamma0/(2 pi) * r/(r^2 + rc^2), which equals the paper's form and is finite at r = 0.
    Raises :class:`ValueError` for negative or non-finite radii or a non-positive core radius.
    """
    r = np.asarray(r_m, dtype=np.float64)
    if not np.isfinite(r).all() or (r < 0.0).any():
        raise ValueError("burnham_hallock_tangential_velocity_mps: radii must be finite and >= 0")
    if not (math.isfinite(core_radius_m) and core_radius_m > 0.0):
        raise ValueError(f"core_radius_m must be positive and finite, got {core_radius_m!r}")
    if not math.isfinite(circulation_m2ps):
        raise ValueError(f"circulation_m2ps must be finite, got {circulation_m2ps!r}")
    return circulation_m2ps / (2.0 * math.pi) * r / (r * r + core_radius_m * core_radius_m)


def wake_onset_factor(distance_behind_m: npt.ArrayLike, onset_length_m: float) -> FloatArray:
    """Onset weight s(d) in [0, 1] (same shape as ``distance_behind_m``): C^1 smoothstep.

    s = 0 for d <= 0 (ahead of the wing), 3u^2 - 2u^3 with u = d / onset_length_m in between,
    1 for d >= onset_length_m.
    """
    u = np.minimum(
        np.maximum(np.asarray(distance_behind_m, dtype=np.float64) / onset_length_m, 0.0), 1.0
    )
    return u * u * (3.0 - 2.0 * u)


class BurnhamHallockWake:
    """The tanker's vortex pair as a :class:`~refuel_core.wind.WindSource`.

    ``velocity_ned_mps(points (N, 3) NED [m], t_s [s]) -> (N, 3) NED [m/s]``. The field moves
    with the tanker (it is steady in the tanker frame), so at a fixed offset from the tanker the
    wake does not change with time.
    """

    def __init__(self, tanker: TankerTrack, params: WakeParams | None = None) -> None:
        self.tanker = tanker
        self.params = params if params is not None else WakeParams()
        p = self.params
        c, s = math.cos(tanker.track_rad), math.sin(tanker.track_rad)
        self._cos = c
        self._sin = s
        # Columns map NED points to tanker-frame coordinates (forward, left, up): the rows of
        # frames.ned_to_tanker's matrix, transposed for ``points @ M``.
        self._ned_to_tanker_cols = np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]]).T
        wing_ned = tanker.point_ned_m([p.wing_offset_fwd_m, 0.0, p.wing_offset_up_m], 0.0)
        # Tanker-frame coordinates of the wing station at t = 0; the forward one grows by V t.
        self._wing0_tanker = wing_ned @ self._ned_to_tanker_cols
        self._half_spacing_m = 0.5 * p.core_spacing_m
        self._rc2_m2 = p.core_radius_m * p.core_radius_m
        self._gamma_over_2pi = p.circulation_m2ps / (2.0 * math.pi)
        # Sink per metre of wake behind the wing: w0 / V [m/m].
        self._sink_per_m = p.descent_rate_mps / tanker.airspeed_mps
        self._onset_length_m = p.onset_length_m
        self._inv_onset_m = 1.0 / p.onset_length_m
        # The evaluation works on five affine functions of the point, one matrix product:
        # columns [d, -dz, dy_port, -dz, dy_stbd] with d the distance behind the wing, dz the
        # height above the local core height and dy the offset to the left of each core, so that
        # columns 1..4 reshape to (N, 2, 2) rows (-dz, dy) per core; q = pts @ lin + c0 + V t c1.
        fwd, left, up = self._ned_to_tanker_cols.T
        f0, l0, u0 = self._wing0_tanker
        k = self._sink_per_m
        h = self._half_spacing_m
        # d = V t - (fwd.p - f0); dz = (up.p - u0) + k d with k = w0 / V; dy = left.p - l0 -/+ h.
        neg_dz = -up + k * fwd
        self._lin = np.column_stack([-fwd, neg_dz, left, neg_dz, left])
        self._c0 = np.array([f0, u0 - k * f0, -l0 - h, u0 - k * f0, -l0 + h])
        self._c1 = np.array([1.0, -k, 0.0, -k, 0.0])
        # Signed strength per core: +Gamma0 about +X for port, -Gamma0 for starboard.
        self._signed_gamma_over_2pi = np.array([1.0, -1.0]) * self._gamma_over_2pi
        # (v_left, v_up) of each core -> NED rows: left = (sin, -cos, 0), up = (0, 0, -1).
        left_up_to_ned = np.array([[self._sin, -self._cos, 0.0], [0.0, 0.0, -1.0]])
        self._terms_to_ned = np.vstack([left_up_to_ned, left_up_to_ned])
        kernels.compile_kernels()

    @property
    def core_spacing_m(self) -> float:
        """Lateral distance between the two cores b0 [m]."""
        return self.params.core_spacing_m

    @property
    def descent_rate_mps(self) -> float:
        """Sink rate of the pair [m/s]."""
        return self.params.descent_rate_mps

    def _tanker_coords(self, pts: FloatArray, t_s: float) -> FloatArray:
        """(N, 3): distance behind the wing, left and up of the wing station [m] at ``t_s``."""
        q = pts @ self._ned_to_tanker_cols
        q -= self._wing0_tanker
        q[:, 0] = self.tanker.airspeed_mps * t_s - q[:, 0]
        return q

    def velocity_ned_mps(self, points_ned_m: FloatArray, t_s: float) -> FloatArray:
        """Wake velocity (N, 3) NED [m/s] at ``points_ned_m`` (N, 3) or (3,) NED [m] at ``t_s``.

        Raises :class:`ValueError` for malformed or non-finite input.
        """
        return self.velocity_ned_mps_prevalidated(validate_points_ned_m(points_ned_m, t_s), t_s)

    def velocity_ned_mps_prevalidated(self, pts: FloatArray, t_s: float) -> FloatArray:
        """As :meth:`velocity_ned_mps` for points already validated (see the wind package)."""
        offset = self._c0 + (self.tanker.airspeed_mps * t_s) * self._c1
        return kernels.wake_velocity(  # type: ignore[no-any-return]
            np.ascontiguousarray(pts), self._lin, offset, self._onset_length_m,
            self._inv_onset_m, self._rc2_m2, self._signed_gamma_over_2pi, self._terms_to_ned,
        )

    def distance_behind_wing_m(self, points_ned_m: FloatArray, t_s: float) -> FloatArray:
        """Along-track distance (N,) [m] of each point behind the wing station (< 0: ahead)."""
        pts = validate_points_ned_m(points_ned_m, t_s)
        return self._tanker_coords(pts, t_s)[:, 0].copy()

    def vortex_centres_ned_m(self, distance_behind_m: npt.ArrayLike, t_s: float) -> FloatArray:
        """Core positions NED [m] at stations ``distance_behind_m`` (shape S, >= 0 m) at ``t_s``.

        Returns shape S + (2, 3): ``[..., PORT, :]`` and ``[..., STARBOARD, :]``. Raises
        :class:`ValueError` for negative or non-finite distances (there is no wake ahead of the
        wing) or a non-finite time.
        """
        d = np.asarray(distance_behind_m, dtype=np.float64)
        if not np.isfinite(d).all() or (d < 0.0).any():
            raise ValueError(
                "vortex_centres_ned_m: distances behind the wing must be finite and >= 0"
            )
        if not math.isfinite(t_s):
            raise ValueError(f"vortex_centres_ned_m: t_s must be finite, got {t_s!r}")
        p = self.params
        wing = self.tanker.point_ned_m([p.wing_offset_fwd_m, 0.0, p.wing_offset_up_m], t_s)
        fwd = np.array([self._cos, self._sin, 0.0])
        left = np.array([self._sin, -self._cos, 0.0])
        down = np.array([0.0, 0.0, 1.0])
        station = wing + d[..., None] * -fwd + (self._sink_per_m * d)[..., None] * down
        port = station + self._half_spacing_m * left
        stbd = station - self._half_spacing_m * left
        return np.stack([port, stbd], axis=-2)

    def vortex_centres_at_points_ned_m(self, points_ned_m: FloatArray, t_s: float) -> FloatArray:
        """Core positions (N, 2, 3) NED [m] in each point's cross-flow plane at ``t_s``.

        For a point ahead of the wing the cores at the wing station are returned.
        """
        d = np.maximum(self.distance_behind_wing_m(points_ned_m, t_s), 0.0)
        return self.vortex_centres_ned_m(d, t_s)

    def core_distances_m(self, points_ned_m: FloatArray, t_s: float) -> FloatArray:
        """Cross-flow distance (N, 2) [m] from each point to the port and starboard core axes.

        Measured in the point's own cross-flow plane (ahead of the wing: to the cores at the wing
        station), e.g. for a keep-out envelope around the cores.
        """
        pts = validate_points_ned_m(points_ned_m, t_s)
        q = self._tanker_coords(pts, t_s)
        d = np.maximum(q[:, 0], 0.0)
        dz = q[:, 2] + self._sink_per_m * d
        dy = q[:, 1][:, None] - np.array([self._half_spacing_m, -self._half_spacing_m])
        return np.hypot(dy, dz[:, None])
