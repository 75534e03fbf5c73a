"""Static equilibrium of the lumped-mass hose-drogue (paper §2.2; issue 4 "What must show").

* every mass balances: the forces are recomputed here from the formulas, independently of the
  model's vectorised code, and summed with the solver's tensions;
* the drogue hangs less and trails further back as airspeed grows (Ro & Kamman 2010 report the
  same trend for the 22.86 m hose of their Table 1);
* magnitudes against the continuous towed-cable equations (Pode 1951 / Irvine 1981 form,
  d(T tau)/ds = -f(tau), dx/ds = tau), integrated here with scipy: the lumped solution converges
  to them as N grows;
* magnitudes against a closed form: with the hose's own drag off, the hose and drogue of Ro &
  Kamman's configuration (hose_params) form a catenary with an end load (Irvine 1981 ch. 1),
  which the lumped model must reproduce; with hose drag on, the drogue must hang above and
  trail behind that catenary. No published table of drogue position against airspeed could be
  retrieved for this project (see the package README), hence this closed-form reference.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from refuel_core.atmosphere import isa
from refuel_core.constants import G0_MPS2
from refuel_core.frames import tanker_to_ned
from refuel_core.params import ParameterError, load_params
from refuel_core.tanker import TankerTrack
from refuel_core.wind import CalmAir
from refuel_drogue_node.analysis import catenary_reference, without_hose_drag
from refuel_drogue_node.hose_model import EquilibriumResult, HoseDrogue
from refuel_drogue_node.hose_params import HoseDrogueParams, HoseParams
from scipy.integrate import solve_ivp

AIRSPEEDS_MPS = (80.0, 100.0, 120.0, 140.0, 160.0, 180.0)


def _hose(n_links: int = 20) -> HoseDrogue:
    params = HoseDrogueParams(hose=HoseParams(n_links=n_links))
    return HoseDrogue(params, CalmAir(), TankerTrack())


def _hand_forces(
    points_ned: np.ndarray, params: HoseDrogueParams, rho: float, airspeed: float
) -> np.ndarray:
    """External forces on every mass, written out link by link (track north, calm air)."""
    hose, drogue = params.hose, params.drogue
    n = hose.n_links
    link = hose.length_m / n
    u = np.array([-airspeed, 0.0, 0.0])  # air relative to masses moving north with the tanker
    forces = np.zeros((n + 1, 3))
    for i in range(1, n + 1):
        mass = hose.linear_density_kgpm * link * (0.5 if i == n else 1.0)
        if i == n:
            mass += drogue.mass_kg
        forces[i, 2] += mass * G0_MPS2
    for k in range(n):
        d = points_ned[k + 1] - points_ned[k]
        e = d / np.linalg.norm(d)
        ut = float(u @ e)
        un = u - ut * e
        cross_flow = 0.5 * rho * hose.normal_drag_coeff * hose.outer_diameter_m * link
        friction = 0.5 * rho * hose.tangential_friction_coeff * math.pi * hose.outer_diameter_m
        drag = cross_flow * np.linalg.norm(un) * un + friction * link * abs(ut) * ut * e
        forces[k] += 0.5 * drag
        forces[k + 1] += 0.5 * drag
    area = math.pi * drogue.diameter_m**2 / 4.0
    forces[n] += 0.5 * rho * area * drogue.drag_coeff * np.linalg.norm(u) * u
    return forces


def _points_ned(eq: EquilibriumResult) -> np.ndarray:
    return tanker_to_ned(eq.points_tanker_m, 0.0)


@pytest.mark.parametrize("airspeed", [80.0, 120.0, 180.0])
def test_force_balance_at_every_mass(airspeed: float) -> None:
    hose = _hose()
    eq = hose.static_equilibrium(airspeed)
    assert eq.converged
    pts = _points_ned(eq)
    rho = isa(TankerTrack().altitude_m).density_kgpm3
    forces = _hand_forces(pts, hose.params, rho, airspeed)
    d = pts[1:] - pts[:-1]
    lengths = np.linalg.norm(d, axis=1)
    assert np.allclose(lengths, hose.params.hose.link_length_m, rtol=1e-12)
    e = d / lengths[:, None]
    scale = float(np.max(np.abs(forces)))
    for i in range(1, hose.n_links + 1):
        below = eq.tensions_n[i] * e[i] if i < hose.n_links else np.zeros(3)
        residual = forces[i] + below - eq.tensions_n[i - 1] * e[i - 1]
        assert np.linalg.norm(residual) < 1e-9 * scale, (i, residual)
    # The model's own dynamics agree: released at this state, no mass accelerates.
    assert eq.max_residual_n < 1e-9 * scale
    # The tanker carries the resultant of all loads on the hose and drogue.
    assert eq.tensions_n[0] * e[0] == pytest.approx(forces[1:].sum(axis=0), rel=1e-9)


def test_trend_with_airspeed() -> None:
    hose = _hose()
    results = [hose.static_equilibrium(v) for v in AIRSPEEDS_MPS]
    drops = np.array([r.drogue_drop_m for r in results])
    trails = np.array([r.drogue_trail_m for r in results])
    tensions = np.array([r.attach_tension_n for r in results])
    assert np.all(np.diff(drops) < 0.0), drops
    assert np.all(np.diff(trails) > 0.0), trails
    assert np.all(np.diff(tensions) > 0.0), tensions
    # Geometry closes: the drogue lies within one hose length of the attach point.
    for r in results:
        assert math.hypot(r.drogue_trail_m, r.drogue_drop_m) < hose.params.hose.length_m
    # Still air: the chain hangs straight down.
    still = hose.static_equilibrium(0.0)
    assert still.drogue_drop_m == pytest.approx(hose.params.hose.length_m, rel=1e-12)
    assert abs(still.drogue_trail_m) < 1e-9


def _continuous_cable(airspeed: float, params: HoseDrogueParams, rho: float) -> np.ndarray:
    """Drogue offset (3,) NED from the attach point for the continuous inextensible cable."""
    hose, drogue = params.hose, params.drogue
    u = np.array([-airspeed, 0.0, 0.0])
    weight = np.array([0.0, 0.0, hose.linear_density_kgpm * G0_MPS2])
    kn = 0.5 * rho * hose.normal_drag_coeff * hose.outer_diameter_m
    kt = 0.5 * rho * hose.tangential_friction_coeff * math.pi * hose.outer_diameter_m

    def rhs(_s: float, y: np.ndarray) -> np.ndarray:
        tau = y[:3] / np.linalg.norm(y[:3])
        ut = float(u @ tau)
        un = u - ut * tau
        load = weight + kn * np.linalg.norm(un) * un + kt * abs(ut) * ut * tau
        return np.concatenate([-load, tau])

    area = math.pi * drogue.diameter_m**2 / 4.0
    drogue_drag = 0.5 * rho * area * drogue.drag_coeff * np.linalg.norm(u) * u
    p_end = np.array([0.0, 0.0, drogue.mass_kg * G0_MPS2]) + drogue_drag
    sol = solve_ivp(
        rhs, (hose.length_m, 0.0), np.concatenate([p_end, np.zeros(3)]), rtol=1e-11, atol=1e-11
    )
    assert sol.success
    return -sol.y[3:, -1]


@pytest.mark.parametrize("airspeed", [100.0, 140.0])
def test_converges_to_continuous_cable(airspeed: float) -> None:
    rho = isa(TankerTrack().altitude_m).density_kgpm3
    errors = []
    for n in (10, 20, 40):
        hose = _hose(n)
        eq = hose.static_equilibrium(airspeed)
        reference = _continuous_cable(airspeed, hose.params, rho)
        errors.append(float(np.linalg.norm(_points_ned(eq)[-1] - reference)))
    # Lumping with half-link end masses converges at second order in 1/N (halving the link
    # quarters the error) and is within a millimetre already at the default N = 20.
    assert errors[1] < 0.3 * errors[0] and errors[2] < 0.3 * errors[1], errors
    assert errors[1] < 1e-3, errors


def _hand_catenary(
    airspeed: float, params: HoseDrogueParams, rho: float
) -> tuple[float, float, float, float]:
    """(trail, drop, H, V_attach) of the drag-free hose loaded by the drogue, written out: the
    horizontal tension is the drogue drag H throughout, the vertical tension grows from the
    drogue weight W by the hose weight w per metre; x' = H/T, z' = V/T integrate to asinh/sqrt."""
    hose, drogue = params.hose, params.drogue
    area = math.pi * drogue.diameter_m**2 / 4.0
    h = 0.5 * rho * airspeed**2 * drogue.drag_coeff * area
    w = hose.linear_density_kgpm * G0_MPS2
    weight = drogue.mass_kg * G0_MPS2
    v_top = weight + w * hose.length_m
    trail = h / w * (math.asinh(v_top / h) - math.asinh(weight / h))
    drop = (math.sqrt(h * h + v_top * v_top) - math.sqrt(h * h + weight * weight)) / w
    return trail, drop, h, v_top


@pytest.mark.parametrize("airspeed", [80.0, 120.0, 180.0])
def test_drag_free_hose_is_the_closed_form_catenary(airspeed: float) -> None:
    rho = isa(TankerTrack().altitude_m).density_kgpm3
    errors = []
    for n in (10, 20, 40):
        params = without_hose_drag(HoseDrogueParams(hose=HoseParams(n_links=n)))
        eq = HoseDrogue(params, CalmAir(), TankerTrack()).static_equilibrium(airspeed)
        assert eq.converged
        trail, drop, h, v_top = _hand_catenary(airspeed, params, rho)
        errors.append(math.hypot(eq.drogue_trail_m - trail, eq.drogue_drop_m - drop))
        # The first link carries everything below it: the drogue drag, the drogue weight and all
        # the hose weight but the half link lumped at the attach point. Exact at any N.
        half_link_weight = (
            0.5 * params.hose.linear_density_kgpm * G0_MPS2 * params.hose.link_length_m
        )
        assert eq.attach_tension_n == pytest.approx(
            math.hypot(h, v_top - half_link_weight), rel=1e-9
        )
        assert abs(eq.drogue_offset_tanker_m[1]) < 1e-12
    # The lumped chain converges to the catenary at second order in 1/N (the error falls by about
    # four when N doubles), and at the default N = 20 it is within a centimetre (0.05 % of L).
    assert errors[1] < 0.3 * errors[0] and errors[2] < 0.3 * errors[1], errors
    assert errors[1] < 0.01, errors
    # The report's closed form is the same formula.
    ref = catenary_reference(HoseDrogueParams(), rho, airspeed)
    trail, drop, h, v_top = _hand_catenary(airspeed, HoseDrogueParams(), rho)
    assert ref.trail_m == pytest.approx(trail, rel=1e-12)
    assert ref.drop_m == pytest.approx(drop, rel=1e-12)
    assert ref.attach_tension_n == pytest.approx(math.hypot(h, v_top), rel=1e-12)
    assert ref.shape_trail_m[0] == 0.0 and ref.shape_drop_m[0] == 0.0
    assert ref.shape_trail_m[-1] == pytest.approx(trail, rel=1e-12)


def test_hose_drag_lifts_the_drogue_above_the_catenary() -> None:
    """Cross-flow on a hose that slopes down and aft at angle phi below the stream has the
    normal component V sin(phi) (-sin(phi), cos(phi)) in (X fwd, Z up): aft and up. So the full
    model's drogue hangs higher and trails further aft than the drag-free catenary, at every
    airspeed, while both follow the same trend."""
    rho = isa(TankerTrack().altitude_m).density_kgpm3
    hose = _hose()
    full_drops, full_trails, cat_drops, cat_trails = [], [], [], []
    for v in AIRSPEEDS_MPS:
        eq = hose.static_equilibrium(v)
        trail, drop, _, _ = _hand_catenary(v, hose.params, rho)
        assert eq.drogue_drop_m < drop and eq.drogue_trail_m > trail, (v, eq.drogue_drop_m, drop)
        full_drops.append(eq.drogue_drop_m)
        full_trails.append(eq.drogue_trail_m)
        cat_drops.append(drop)
        cat_trails.append(trail)
    for series, sign in ((full_drops, -1), (cat_drops, -1), (full_trails, 1), (cat_trails, 1)):
        assert np.all(sign * np.diff(series) > 0.0), series


def test_equilibrium_in_a_uniform_crosswind_leans_with_the_relative_flow() -> None:
    class Crosswind:
        def velocity_ned_mps(self, points_ned_m: np.ndarray, t_s: float) -> np.ndarray:
            return np.tile([0.0, 3.0, 0.0], (len(points_ned_m), 1))

    hose = HoseDrogue(HoseDrogueParams(), Crosswind(), TankerTrack())
    eq = hose.static_equilibrium(use_wind=True, t_s=0.0)
    calm = hose.static_equilibrium()
    assert eq.converged
    # Air moving east pushes the drogue east, i.e. to the tanker's right (Y < 0).
    assert eq.drogue_offset_tanker_m[1] < -0.1
    # A small crosswind of 3 m/s on 120 m/s leans the drogue by about L_trail * 3 / 120.
    lean = -eq.drogue_offset_tanker_m[1] / calm.drogue_trail_m
    assert lean == pytest.approx(3.0 / 120.0, rel=0.1)


def test_bad_parameters_fail_loudly() -> None:
    with pytest.raises(ParameterError, match="n_links"):
        load_params(HoseDrogueParams, "drogue_node", overrides=["hose.n_links:=1"])
    with pytest.raises(ParameterError, match="length_m"):
        load_params(HoseDrogueParams, "drogue_node", overrides=["hose.length_m:=-3.0"])
    with pytest.raises(ParameterError, match="station"):
        load_params(HoseDrogueParams, "drogue_node", overrides=["attach.station:=tail_hook"])
    params = load_params(
        HoseDrogueParams, "drogue_node", overrides=["attach.station:=right_pod", "hose.n_links:=24"]
    )
    assert params.hose.n_links == 24
    assert params.attach.resolved_offset_tanker_m[1] < 0.0
    with pytest.raises(ValueError):
        _hose().static_equilibrium(float("nan"))
