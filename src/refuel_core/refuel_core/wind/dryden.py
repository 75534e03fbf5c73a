"""Frozen, seeded Dryden turbulence (MIL-F-8785C §3.7.2) as a field in the air mass.

What it is
----------
MIL-F-8785C defines the Dryden model by the one-dimensional spectra of the three gust components
along the flight path, in spatial frequency Omega [rad/m] (one-sided, each integrating to sigma^2
over 0 < Omega < inf)::

    Phi_u(Omega) = sigma_u^2 (2 L_u / pi) / (1 + (L_u Omega)^2)
    Phi_v(Omega) = sigma_v^2 (L_v / pi) (1 + 3 (L_v Omega)^2) / (1 + (L_v Omega)^2)^2
    Phi_w(Omega) = sigma_w^2 (L_w / pi) (1 + 3 (L_w Omega)^2) / (1 + (L_w Omega)^2)^2

with autocorrelations R_u(xi) = sigma_u^2 exp(-|xi|/L_u) and
R_v,w(xi) = sigma^2 (1 - |xi|/(2L)) exp(-|xi|/L). Above 2000 ft the scale lengths are
L_u = L_v = L_w = 1750 ft (533.4 m) and sigma_u = sigma_v = sigma_w (§3.7.2.1-3.7.2.2).

The spec turns these into time histories for one aircraft through Taylor's frozen-turbulence
hypothesis (time = distance / airspeed). Here the same hypothesis is applied the other way round:
each component is a *fixed random function of the along-track coordinate of the air mass*,
s = north cos(track) + east sin(track) [m], and every body samples it where it is. The air mass is
at rest in NED (as :class:`~refuel_core.tanker.TankerTrack` assumes), so the field does not depend
on time at all: a drogue and a receiver 10 m behind it, both flying at V, see the same gust 10/V
seconds apart, and restarting a run with the same seed replays the same air.

How it is synthesised
---------------------
Spectral representation with random phases and deterministic amplitudes (Shinozuka & Deodatis,
Appl. Mech. Rev. 44, 1991): f(s) = sum_k A_k cos(Omega_k s + phi_k) over the harmonics
Omega_k = 2 pi k / P of a long period P, with A_k = sqrt(2 Phi(Omega_k) dOmega) and phases phi_k
uniform on [0, 2 pi) from ``numpy.random.default_rng(seed)``. The sum is done once by an inverse
real FFT onto a grid of ``grid_spacing_m`` (default 1 m), stored as a table and linearly
interpolated. The amplitudes are rescaled so that the variance over one period is exactly sigma^2
(the discrete sum misses the DC term and the spectrum beyond the grid's Nyquist frequency, about
0.4 % of the variance for P = 131 km and L = 533 m). Evaluating 25 points is one matrix-vector
product, one table gather and one interpolation.

Limits (by design)
------------------
* One-dimensional: the gusts vary along the track only. Points that differ only laterally or
  vertically see the same gust, so there is no spanwise gust gradient (no p_g, q_g, r_g of
  MIL-F-8785C §3.7.2.3) and no turbulence rolling moment. The true lateral correlation over the
  separations that matter here (receiver-drogue offsets of a few metres, a 10 m span) is above
  0.98 for L = 533 m, so the error is small where docking happens; far off-track (tens of metres
  laterally) the real field would decorrelate and this one does not.
* Frozen: no eddy decay. Valid while sigma / V is small (3 / 120 = 0.025) and the times between
  bodies are short against the eddy lifetime L / sigma (about 180 s).
* Periodic with period P (default 131 072 m, about 18 min of flight at 120 m/s).
* The high-altitude model only: below 2000 ft MIL-F-8785C uses altitude-dependent scale lengths
  and intensities that depend on the wind at 20 ft; the presets refuse such altitudes and explicit
  sigmas and scale lengths must be given there.
"""

from __future__ import annotations

import enum
import functools
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from refuel_core.constants import DRYDEN_SCALE_LENGTH_HIGH_M, FT_TO_M, PAPER_SIGMA_W_MPS
from refuel_core.params import ParameterError, param
from refuel_core.tanker import TankerTrack
from refuel_core.wind import FloatArray, kernels, validate_points_ned_m

#: Lowest altitude of MIL-F-8785C's medium/high-altitude model [m] (2000 ft, §3.7.2.1).
HIGH_ALTITUDE_MODEL_MIN_M = 2000.0 * FT_TO_M

#: MIL-F-8785C Figure 7 (p. 49), turbulence intensity sigma [ft/s] against altitude [ft] for each
#: probability of exceedance, as tabulated in JSBSim's FGWinds.cpp (POE_Table, rows 3-6).
#: Light, moderate and severe are the 1e-2, 1e-3 and 1e-5 curves (MIL-F-8785C §3.7.2.2).
_FIG7_ALTITUDE_FT = (
    500.0,
    1750.0,
    3750.0,
    7500.0,
    15000.0,
    25000.0,
    35000.0,
    45000.0,
    55000.0,
    65000.0,
    75000.0,
    80000.0,
)
_FIG7_SIGMA_FTPS = {
    "1e-2": (6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),
    "1e-3": (8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0),
    "1e-4": (11.8, 13.0, 16.0, 15.1, 11.6, 9.7, 8.1, 8.2, 7.9, 4.9, 3.2, 2.1),
    "1e-5": (15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),
}

#: Default synthesis grid spacing [m]: 1 m keeps the variance beyond the grid's Nyquist wavenumber
#: (2/pi) atan(dx / (pi L)) below 0.1 % for L = 533 m, and is finer than the 1.2 m a body at
#: 120 m/s covers per 10 ms step.
DEFAULT_GRID_SPACING_M = 1.0
#: Default period of the synthesised field [m]: 2^17 m, about 250 scale lengths (so the lowest
#: harmonic is far below 1/L) and 18 minutes of flight at 120 m/s.
DEFAULT_PERIOD_M = float(2**17)
#: Smallest period, in scale lengths, for the discrete spectrum to resolve the Dryden peak region.
MIN_PERIOD_SCALE_LENGTHS = 20.0


class GustComponent(enum.Enum):
    """The three Dryden gust components: along the track, lateral (right), vertical (down)."""

    U = "u"
    V = "v"
    W = "w"


class TurbulencePreset(enum.Enum):
    """Turbulence intensity presets (MIL-F-8785C §3.7.2.2, Figure 7, at the tanker's altitude)."""

    CALM = "calm"
    #: Probability of exceedance 1e-2 (MIL-F-8785C "light"); about 1.1 m/s at 6000 m.
    LIGHT = "light"
    #: Probability of exceedance 1e-3 ("moderate"); about 2.2 m/s at 6000 m.
    MODERATE = "moderate"
    #: The paper's sigma_w = 3.0 m/s (Table 1), between moderate and 1e-4, at any altitude.
    PAPER = "paper"
    #: Probability of exceedance 1e-4; about 3.3 m/s at 6000 m.
    EXCEEDANCE_1E4 = "exceedance_1e-4"
    #: Probability of exceedance 1e-5 ("severe"); about 6.4 m/s at 6000 m.
    SEVERE = "severe"


_PRESET_CURVE = {
    TurbulencePreset.LIGHT: "1e-2",
    TurbulencePreset.MODERATE: "1e-3",
    TurbulencePreset.EXCEEDANCE_1E4: "1e-4",
    TurbulencePreset.SEVERE: "1e-5",
}


def mil_f_8785c_sigma_mps(altitude_m: float, exceedance: str) -> float:
    """High-altitude turbulence intensity [m/s] at ``altitude_m`` for an exceedance curve.

    ``exceedance`` is one of "1e-2", "1e-3", "1e-4", "1e-5" (MIL-F-8785C Figure 7, linearly
    interpolated in altitude as JSBSim does). Raises :class:`ValueError` below 2000 ft, above the
    table, or for an unknown curve.
    """
    if exceedance not in _FIG7_SIGMA_FTPS:
        raise ValueError(f"unknown exceedance curve {exceedance!r}; use {sorted(_FIG7_SIGMA_FTPS)}")
    altitude_ft = altitude_m / FT_TO_M
    if not (
        math.isfinite(altitude_m)
        and HIGH_ALTITUDE_MODEL_MIN_M <= altitude_m
        and altitude_ft <= _FIG7_ALTITUDE_FT[-1]
    ):
        raise ValueError(
            f"altitude {altitude_m!r} m outside MIL-F-8785C's high-altitude model "
            f"[{HIGH_ALTITUDE_MODEL_MIN_M:.0f}, {_FIG7_ALTITUDE_FT[-1] * FT_TO_M:.0f}] m; "
            "give the sigmas and scale lengths explicitly"
        )
    sigma_ftps = float(np.interp(altitude_ft, _FIG7_ALTITUDE_FT, _FIG7_SIGMA_FTPS[exceedance]))
    return sigma_ftps * FT_TO_M


def dryden_psd(
    component: GustComponent, omega_radpm: npt.ArrayLike, sigma_mps: float, scale_length_m: float
) -> FloatArray:
    """One-sided Dryden spectrum Phi(Omega) [(m/s)^2 / (rad/m)] at spatial frequencies [rad/m].

    MIL-F-8785C §3.7.2.1 forms (see the module notes); integrates to sigma^2 over (0, inf).
    """
    om = np.asarray(omega_radpm, dtype=np.float64)
    x2 = (scale_length_m * om) ** 2
    if component is GustComponent.U:
        return sigma_mps**2 * (2.0 * scale_length_m / math.pi) / (1.0 + x2)
    return sigma_mps**2 * (scale_length_m / math.pi) * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2


def dryden_autocorrelation(
    component: GustComponent, lag_m: npt.ArrayLike, sigma_mps: float, scale_length_m: float
) -> FloatArray:
    """Autocorrelation R(xi) [(m/s)^2] of a Dryden component at spatial lags ``lag_m`` [m]."""
    x = np.abs(np.asarray(lag_m, dtype=np.float64)) / scale_length_m
    if component is GustComponent.U:
        return sigma_mps**2 * np.exp(-x)
    return sigma_mps**2 * (1.0 - 0.5 * x) * np.exp(-x)


@dataclass(frozen=True)
class DrydenParams:
    """Dryden turbulence: intensity (a preset or explicit sigmas), scale lengths, seed, synthesis.

    An explicit ``sigma_*_mps`` replaces the preset's value for that component; the preset gives
    sigma_u = sigma_v = sigma_w (MIL-F-8785C §3.7.2.2 at altitude).
    """

    preset: TurbulencePreset = param(
        TurbulencePreset.PAPER,
        "intensity preset: calm, light, moderate, paper, exceedance_1e-4, severe",
    )
    sigma_u_mps: float | None = param(
        None, "explicit along-track intensity [m/s] (None: preset)", low=0.0
    )
    sigma_v_mps: float | None = param(
        None, "explicit lateral intensity [m/s] (None: preset)", low=0.0
    )
    sigma_w_mps: float | None = param(
        None, "explicit vertical intensity [m/s] (None: preset)", low=0.0
    )
    scale_length_u_m: float = param(
        DRYDEN_SCALE_LENGTH_HIGH_M, "L_u [m] (1750 ft above 2000 ft, MIL-F-8785C)", low=1.0
    )
    scale_length_v_m: float = param(DRYDEN_SCALE_LENGTH_HIGH_M, "L_v [m]", low=1.0)
    scale_length_w_m: float = param(DRYDEN_SCALE_LENGTH_HIGH_M, "L_w [m]", low=1.0)
    seed: int = param(0, "seed of the random phases (same seed, same air)", low=0)
    grid_spacing_m: float = param(
        DEFAULT_GRID_SPACING_M, "synthesis grid spacing [m]", low=0.01, high=50.0
    )
    period_m: float = param(
        DEFAULT_PERIOD_M,
        "minimum period of the field [m] (rounded up to 2^k grid cells)",
        low=1000.0,
    )

    def __post_init__(self) -> None:
        if not isinstance(self.preset, TurbulencePreset):
            raise ParameterError("preset", f"expected a TurbulencePreset, got {self.preset!r}")
        for name in ("sigma_u_mps", "sigma_v_mps", "sigma_w_mps"):
            value = getattr(self, name)
            if value is not None and not (
                _is_number(value) and math.isfinite(value) and value >= 0
            ):
                raise ParameterError(name, f"must be None or a finite number >= 0, got {value!r}")
        for name in (
            "scale_length_u_m",
            "scale_length_v_m",
            "scale_length_w_m",
            "grid_spacing_m",
            "period_m",
        ):
            value = getattr(self, name)
            if not (_is_number(value) and math.isfinite(value) and value > 0.0):
                raise ParameterError(name, f"must be a finite number > 0, got {value!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("seed", f"must be an integer >= 0, got {self.seed!r}")
        if self.period_m < MIN_PERIOD_SCALE_LENGTHS * max(self.scale_lengths_m):
            raise ParameterError(
                "period_m", f"must be at least {MIN_PERIOD_SCALE_LENGTHS:g} scale lengths"
            )
        if self.grid_spacing_m > 0.1 * min(self.scale_lengths_m):
            raise ParameterError("grid_spacing_m", "must be at most a tenth of the scale lengths")

    @property
    def scale_lengths_m(self) -> tuple[float, float, float]:
        """(L_u, L_v, L_w) [m]."""
        return (self.scale_length_u_m, self.scale_length_v_m, self.scale_length_w_m)

    def sigmas_mps(self, altitude_m: float) -> tuple[float, float, float]:
        """(sigma_u, sigma_v, sigma_w) [m/s] at ``altitude_m`` (presets depend on altitude).

        The preset is looked up only for components without an explicit value, so with all
        three given any altitude works; a table preset below 2000 ft raises :class:`ValueError`.
        """
        explicit = (self.sigma_u_mps, self.sigma_v_mps, self.sigma_w_mps)
        base = 0.0
        if any(e is None for e in explicit):
            if self.preset is TurbulencePreset.PAPER:
                base = PAPER_SIGMA_W_MPS
            elif self.preset is not TurbulencePreset.CALM:
                base = mil_f_8785c_sigma_mps(altitude_m, _PRESET_CURVE[self.preset])
        u, v, w = (base if e is None else float(e) for e in explicit)
        return (u, v, w)


def _is_number(value: object) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | float)


#: Synthesised fields kept per process (:func:`_synthesise`): the plant and the hose-drogue of
#: one run build the same field, and about 10 MB each bounds the cache.
SYNTHESIS_CACHE_SIZE = 2


@functools.lru_cache(maxsize=SYNTHESIS_CACHE_SIZE)
def _synthesise(
    params: DrydenParams, sigmas_mps: tuple[float, float, float], track_rad: float
) -> tuple[FloatArray, FloatArray]:
    """The frozen field of ``params`` along ``track_rad`` [rad] (see the module notes): the
    interpolation table (n, 6) of NED values [m/s] and steps to the next node, and the (u, v, w)
    components (n, 3) [m/s] on the grid; read-only, since instances share them."""
    dx = params.grid_spacing_m
    n = 1 << max(4, math.ceil(math.log2(params.period_m / dx)))
    period_m = n * dx
    rng = np.random.default_rng(params.seed)
    # Harmonics 1 .. n/2 - 1 carry the field; DC and Nyquist are left at zero.
    k = np.arange(n // 2 + 1)
    omega = 2.0 * math.pi * k / period_m
    d_omega = 2.0 * math.pi / period_m
    phases = rng.uniform(0.0, 2.0 * math.pi, size=(3, k.size))
    track_components = np.empty((n, 3))
    for i, comp in enumerate(GustComponent):
        sigma, length = sigmas_mps[i], params.scale_lengths_m[i]
        amp = np.sqrt(2.0 * dryden_psd(comp, omega, 1.0, length) * d_omega)
        amp[0] = 0.0
        amp[-1] = 0.0
        # Variance of sum A_k cos(...) over a period is sum A_k^2 / 2: scale it to sigma^2.
        amp *= sigma / math.sqrt(0.5 * float(np.sum(amp * amp)))
        # irfft(X)[j] = (1/n) (2 Re sum_k X_k e^{2 pi i k j / n}) for zero DC and Nyquist, so
        # X_k = (n / 2) A_k e^{i phi_k} gives sum_k A_k cos(Omega_k s_j + phi_k).
        spectrum = 0.5 * n * amp * np.exp(1j * phases[i])
        track_components[:, i] = np.fft.irfft(spectrum, n=n)
    c, s = math.cos(track_rad), math.sin(track_rad)
    # (u fwd, v right, w down) -> NED: fwd = (c, s, 0), right = (-s, c, 0), down = (0, 0, 1).
    to_ned = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    ned = track_components @ to_ned.T
    # Table row j: the value at grid node j and the step to node j + 1 (periodic).
    table = np.ascontiguousarray(np.hstack([ned, np.roll(ned, -1, axis=0) - ned]))
    table.flags.writeable = False
    track_components.flags.writeable = False
    return table, track_components


class DrydenTurbulence:
    """Frozen Dryden turbulence along the tanker's track, a :class:`~refuel_core.wind.WindSource`.

    ``velocity_ned_mps(points (N, 3) NED [m], t_s [s]) -> (N, 3) NED [m/s]``; independent of
    ``t_s`` (frozen air at rest in NED). The components (u, v, w) are along the track, to its
    right and down, so the NED gust is u fwd + v right + w down.
    """

    def __init__(self, params: DrydenParams, tanker: TankerTrack) -> None:
        self.params = params
        self.tanker = tanker
        self.sigmas_mps = params.sigmas_mps(tanker.altitude_m)
        dx = params.grid_spacing_m
        n = 1 << max(4, math.ceil(math.log2(params.period_m / dx)))
        self.grid_spacing_m = dx
        self.period_m = n * dx
        self._n = n
        self._mask = n - 1
        self._table, self._track_components = _synthesise(
            params, self.sigmas_mps, float(tanker.track_rad)
        )
        c, s = math.cos(tanker.track_rad), math.sin(tanker.track_rad)
        self._dir_grid = np.array([c, s, 0.0]) / dx
        kernels.compile_kernels()

    def along_track_coordinate_m(self, points_ned_m: FloatArray) -> FloatArray:
        """Air-mass coordinate s (N,) [m] of each point along the track direction."""
        pts = validate_points_ned_m(points_ned_m, 0.0)
        return pts @ self._dir_grid * self.grid_spacing_m

    def velocity_ned_mps(self, points_ned_m: FloatArray, t_s: float) -> FloatArray:
        """Gust velocity (N, 3) NED [m/s]; raises :class:`ValueError` for malformed input."""
        return self.velocity_ned_mps_prevalidated(validate_points_ned_m(points_ned_m, t_s), t_s)

    def velocity_ned_mps_prevalidated(self, pts: FloatArray, t_s: float) -> FloatArray:
        """As :meth:`velocity_ned_mps` for points already validated (see the wind package)."""
        out = np.empty((pts.shape[0], 3))
        kernels.dryden_velocity(
            np.ascontiguousarray(pts), self._dir_grid, self._table, self._mask, out
        )
        return out

    def components_mps(self, s_m: npt.ArrayLike) -> FloatArray:
        """(u, v, w) (S, 3) [m/s] at along-track coordinates ``s_m`` (S,) [m], interpolated."""
        s = np.asarray(s_m, dtype=np.float64).reshape(-1)
        if not np.isfinite(s).all():
            raise ValueError("components_mps: coordinates must be finite")
        x = s / self.grid_spacing_m
        i = np.floor(x)
        frac = (x - i)[:, None]
        j = i.astype(np.intp) & self._mask
        a = self._track_components[j]
        b = self._track_components[(j + 1) & self._mask]
        return a + (b - a) * frac
