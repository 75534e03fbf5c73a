"""Frozen Dryden turbulence: intensities, spectrum/autocorrelation form, seeding, frozen field.

The reference formulas here are written out independently of the module (MIL-F-8785C §3.7.2):
R_u(xi) = sigma^2 exp(-xi/L), R_v,w(xi) = sigma^2 (1 - xi/(2L)) exp(-xi/L), and the spectra
Phi_u = sigma^2 (2L/pi) / (1 + (L Omega)^2),
Phi_v,w = sigma^2 (L/pi) (1 + 3 (L Omega)^2) / (1 + (L Omega)^2)^2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from refuel_core.params import ParameterError, load_params
from refuel_core.tanker import TankerTrack
from refuel_core.wind import WindSource
from refuel_core.wind.dryden import (
    DrydenParams,
    DrydenTurbulence,
    GustComponent,
    TurbulencePreset,
    dryden_autocorrelation,
    dryden_psd,
    mil_f_8785c_sigma_mps,
)
from scipy.integrate import quad
from scipy.optimize import curve_fit

L_M = 1750.0 * 0.3048  # 533.4 m
FT = 0.3048
TRACK = math.radians(35.0)


def track_frame(track_rad: float) -> np.ndarray:
    """Rows: forward, right, down unit vectors in NED."""
    c, s = math.cos(track_rad), math.sin(track_rad)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def full_period_record(turb: DrydenTurbulence, offset_m: float = 0.37) -> np.ndarray:
    """(n, 3) gust components (u fwd, v right, w down) sampled along the track over one period.

    Sampled through the public NED interface at points 1 m apart, off the synthesis grid by
    ``offset_m``, and at a lateral/vertical offset so that the along-track coordinate is what
    matters.
    """
    n = int(round(turb.period_m / turb.grid_spacing_m))
    s = offset_m + np.arange(n) * turb.grid_spacing_m
    frame = track_frame(turb.tanker.track_rad)
    pts = s[:, None] * frame[0] + 7.0 * frame[1] + np.array([0.0, 0.0, -6000.0])
    return turb.velocity_ned_mps(pts, 12.0) @ frame.T


def circular_autocorrelation(x: np.ndarray, max_lag: int) -> np.ndarray:
    x = x - x.mean()
    spec = np.fft.rfft(x)
    acf = np.fft.irfft(spec * np.conj(spec), n=x.size) / x.size
    return acf[: max_lag + 1]


@pytest.fixture(scope="module")
def paper_turbulence() -> DrydenTurbulence:
    return DrydenTurbulence(DrydenParams(seed=7), TankerTrack(track_rad=TRACK))


@pytest.fixture(scope="module")
def paper_record(paper_turbulence: DrydenTurbulence) -> np.ndarray:
    return full_period_record(paper_turbulence)


def test_presets_at_6000_m_match_mil_f_8785c_figure_7() -> None:
    alt_ft = 6000.0 / FT  # 19685 ft, between the 15000 and 25000 ft columns
    frac = (alt_ft - 15000.0) / 10000.0
    # (15000 ft, 25000 ft) values [ft/s] of the Figure 7 curves, by hand.
    by_hand = {
        TurbulencePreset.LIGHT: (4.6 + frac * (2.7 - 4.6)) * FT,
        TurbulencePreset.MODERATE: (8.0 + frac * (6.6 - 8.0)) * FT,
        TurbulencePreset.EXCEEDANCE_1E4: (11.6 + frac * (9.7 - 11.6)) * FT,
        TurbulencePreset.SEVERE: (22.1 + frac * (20.0 - 22.1)) * FT,
    }
    design_figures = {
        TurbulencePreset.LIGHT: 1.1,
        TurbulencePreset.MODERATE: 2.2,
        TurbulencePreset.EXCEEDANCE_1E4: 3.3,
        TurbulencePreset.SEVERE: 6.4,
    }
    for preset, sigma in by_hand.items():
        got = DrydenParams(preset=preset).sigmas_mps(6000.0)
        assert got == pytest.approx((sigma, sigma, sigma), rel=1e-12)
        assert got[2] == pytest.approx(design_figures[preset], abs=0.06)
    assert DrydenParams(preset=TurbulencePreset.PAPER).sigmas_mps(6000.0) == (3.0, 3.0, 3.0)
    assert DrydenParams(preset=TurbulencePreset.CALM).sigmas_mps(6000.0) == (0.0, 0.0, 0.0)
    mixed = DrydenParams(preset=TurbulencePreset.CALM, sigma_w_mps=2.5)
    assert mixed.sigmas_mps(6000.0) == (0.0, 0.0, 2.5)


def test_low_altitude_needs_explicit_values() -> None:
    with pytest.raises(ValueError, match="high-altitude"):
        mil_f_8785c_sigma_mps(300.0, "1e-3")
    with pytest.raises(ValueError, match="high-altitude"):
        DrydenTurbulence(DrydenParams(preset=TurbulencePreset.LIGHT), TankerTrack(altitude_m=300.0))
    explicit = DrydenParams(sigma_u_mps=1.0, sigma_v_mps=1.0, sigma_w_mps=0.5)
    assert DrydenTurbulence(explicit, TankerTrack(altitude_m=300.0)).sigmas_mps == (1.0, 1.0, 0.5)


def test_params_from_yaml_style_values() -> None:
    p = load_params(DrydenParams, "sim", overrides=["preset:=moderate", "seed:=42"])
    assert p.preset is TurbulencePreset.MODERATE and p.seed == 42
    p = load_params(DrydenParams, "sim", overrides=["preset:=SEVERE", "sigma_w_mps:=3"])
    assert p.preset is TurbulencePreset.SEVERE and p.sigma_w_mps == 3.0
    with pytest.raises(ParameterError, match="preset"):
        load_params(DrydenParams, "sim", overrides=["preset:=hurricane"])
    with pytest.raises(ParameterError, match="seed"):
        load_params(DrydenParams, "sim", overrides=["seed:=-1"])
    with pytest.raises(ParameterError, match="sigma_u_mps"):
        DrydenParams(sigma_u_mps=math.nan)
    with pytest.raises(ParameterError, match="period_m"):
        DrydenParams(period_m=5000.0)
    with pytest.raises(ParameterError, match="scale_length_w_m"):
        DrydenParams(scale_length_w_m=-3.0)


def test_psd_formulas_and_their_integral() -> None:
    sigma, length = 3.0, L_M
    om = np.array([0.0, 1.0 / length, 0.01])
    x2 = (length * om) ** 2
    np.testing.assert_allclose(
        dryden_psd(GustComponent.U, om, sigma, length), 9.0 * 2 * length / math.pi / (1 + x2)
    )
    for comp in (GustComponent.V, GustComponent.W):
        np.testing.assert_allclose(
            dryden_psd(comp, om, sigma, length),
            9.0 * length / math.pi * (1 + 3 * x2) / (1 + x2) ** 2,
        )
    for comp in GustComponent:

        def phi(w: float, comp: GustComponent = comp) -> float:
            return float(dryden_psd(comp, w, sigma, length))

        integral, _ = quad(phi, 0.0, np.inf)
        assert integral == pytest.approx(sigma**2, rel=1e-6)
        # Wiener-Khinchin: R(xi) = int_0^inf Phi(Omega) cos(Omega xi) dOmega.
        for lag in (0.5 * length, length, 2.0 * length):
            r, _ = quad(
                phi,
                0.0,
                np.inf,
                weight="cos",
                wvar=lag,
            )
            assert r == pytest.approx(
                float(dryden_autocorrelation(comp, lag, sigma, length)), abs=1e-6
            )


def test_is_a_frozen_wind_source(paper_turbulence: DrydenTurbulence) -> None:
    assert isinstance(paper_turbulence, WindSource)
    assert paper_turbulence.period_m >= 131072.0


def test_standard_deviation_over_a_long_record(paper_record: np.ndarray) -> None:
    std = paper_record.std(axis=0)
    mean = paper_record.mean(axis=0)
    for i in range(3):
        assert std[i] == pytest.approx(3.0, rel=0.10), f"component {i}: std {std[i]:.3f}"
        assert abs(mean[i]) < 0.05
    # Moderate preset, another seed and track: same check against its own target.
    tanker = TankerTrack(track_rad=-2.0)
    moderate = DrydenTurbulence(DrydenParams(preset=TurbulencePreset.MODERATE, seed=3), tanker)
    target = moderate.sigmas_mps[0]
    assert full_period_record(moderate, 0.81).std(axis=0) == pytest.approx([target] * 3, rel=0.10)


def _fit_length(lags: np.ndarray, acf: np.ndarray, comp: GustComponent) -> tuple[float, float]:
    def model(xi: np.ndarray, sigma2: float, length: float) -> np.ndarray:
        if comp is GustComponent.U:
            return sigma2 * np.exp(-xi / length)
        return sigma2 * (1.0 - xi / (2.0 * length)) * np.exp(-xi / length)

    (sigma2, length), _ = curve_fit(model, lags, acf, p0=(acf[0], 300.0))
    return float(sigma2), float(length)


def test_autocorrelation_has_the_dryden_form(paper_record: np.ndarray) -> None:
    max_lag = int(3 * L_M)
    lags = np.arange(max_lag + 1, dtype=float)
    for i, comp in enumerate(GustComponent):
        acf = circular_autocorrelation(paper_record[:, i], max_lag)
        sigma2, length = _fit_length(lags, acf, comp)
        assert length == pytest.approx(L_M, rel=0.15), f"{comp}: fitted L = {length:.1f} m"
        assert sigma2 == pytest.approx(9.0, rel=0.10)
    # The forms differ: u keeps e^-2 of its variance at 2L, v and w cross zero there.
    two_l = int(round(2 * L_M))
    acf_u = circular_autocorrelation(paper_record[:, 0], two_l)
    acf_w = circular_autocorrelation(paper_record[:, 2], two_l)
    assert acf_u[two_l] / acf_u[0] == pytest.approx(math.exp(-2.0), abs=0.03)
    assert abs(acf_w[two_l] / acf_w[0]) < 0.03
    assert acf_w[int(L_M)] / acf_w[0] == pytest.approx(0.5 * math.exp(-1.0), abs=0.03)


def test_same_seed_same_field_other_seed_uncorrelated(paper_record: np.ndarray) -> None:
    tanker = TankerTrack(track_rad=TRACK)
    again = full_period_record(DrydenTurbulence(DrydenParams(seed=7), tanker))
    np.testing.assert_array_equal(again, paper_record)
    other = full_period_record(DrydenTurbulence(DrydenParams(seed=8), tanker))
    n = paper_record.shape[0]
    # Sample correlation of two independent records of length T has standard deviation
    # sqrt(int R^2 dxi / (sigma^4 T)): sqrt(L/T) for u, sqrt(0.625 L/T) for v, w (about 0.06).
    bound = 4.0 * math.sqrt(L_M / n)
    for i in range(3):
        rho = np.corrcoef(paper_record[:, i], other[:, i])[0, 1]
        assert abs(rho) < bound, f"component {i}: rho = {rho:.3f}"
    assert not np.allclose(other, paper_record)
    # The three components of one field are independent too.
    for i, j in ((0, 1), (0, 2), (1, 2)):
        assert abs(np.corrcoef(paper_record[:, i], paper_record[:, j])[0, 1]) < bound


def test_frozen_field_two_bodies_same_gust_a_moment_apart(
    paper_turbulence: DrydenTurbulence,
) -> None:
    tanker = paper_turbulence.tanker
    v = tanker.airspeed_mps
    # Drogue 20 m behind the tanker at t; receiver 10 m further behind (30 m) at t + 10/V: it is
    # then where the drogue was, and feels the gust the drogue felt.
    for t in (0.0, 3.7, 41.0):
        drogue = tanker.point_ned_m([-20.0, 1.0, -4.0], t)
        receiver = tanker.point_ned_m([-30.0, 1.0, -4.0], t + 10.0 / v)
        g_d = paper_turbulence.velocity_ned_mps(drogue, t)
        g_r = paper_turbulence.velocity_ned_mps(receiver, t + 10.0 / v)
        np.testing.assert_allclose(g_r, g_d, atol=1e-12)
        # At the same instant they are 10 m apart in the air and feel different gusts.
        g_r_now = paper_turbulence.velocity_ned_mps(tanker.point_ned_m([-30.0, 1.0, -4.0], t), t)
        assert np.abs(g_r_now - g_d).max() > 1e-3
    # Frozen: the time argument does not matter at a fixed point.
    p = np.array([[100.0, 50.0, -6000.0]])
    np.testing.assert_array_equal(
        paper_turbulence.velocity_ned_mps(p, 0.0), paper_turbulence.velocity_ned_mps(p, 1e4)
    )
    # One-dimensional along the track (documented limit): a lateral or vertical shift changes
    # nothing.
    frame = track_frame(tanker.track_rad)
    q = p + 12.0 * frame[1] - 5.0 * frame[2]
    np.testing.assert_allclose(
        paper_turbulence.velocity_ned_mps(q, 0.0), paper_turbulence.velocity_ned_mps(p, 0.0)
    )


def test_field_is_continuous_and_periodic(paper_turbulence: DrydenTurbulence) -> None:
    frame = track_frame(paper_turbulence.tanker.track_rad)
    s = np.array([1000.0, 1000.0 + 1e-7, 5000.5])
    pts = s[:, None] * frame[0]
    g = paper_turbulence.velocity_ned_mps(pts, 0.0)
    assert np.abs(g[1] - g[0]).max() < 1e-5
    wrapped = paper_turbulence.velocity_ned_mps(pts + paper_turbulence.period_m * frame[0], 0.0)
    np.testing.assert_allclose(wrapped, g, atol=1e-9)
    np.testing.assert_allclose(paper_turbulence.components_mps(s), g @ frame.T, atol=1e-12)


def test_bad_input_raises(paper_turbulence: DrydenTurbulence) -> None:
    with pytest.raises(ValueError, match="not finite"):
        paper_turbulence.velocity_ned_mps(np.array([[math.nan, 0.0, 0.0]]), 0.0)
    with pytest.raises(ValueError, match="not finite"):
        paper_turbulence.velocity_ned_mps(np.array([[0.0, 0.0, -math.inf]]), 0.0)
    with pytest.raises(ValueError, match="shape"):
        paper_turbulence.velocity_ned_mps(np.zeros((2, 3, 1)), 0.0)
    with pytest.raises(ValueError, match="t_s"):
        paper_turbulence.velocity_ned_mps(np.zeros(3), math.inf)
