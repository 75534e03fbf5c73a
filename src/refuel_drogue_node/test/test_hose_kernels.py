"""The compiled hose kernels against the NumPy formulation they replace (kept here only).

The references below are the hose model's NumPy code as it was before the kernels (RATTLE with
LAPACK's dgtsv); the kernels evaluate the same expressions in the same order, so most results
agree to the last bit, and everything to within a few ulps.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
from refuel_core.constants import G0_MPS2
from refuel_core.records import AircraftState
from refuel_core.tanker import TankerTrack
from refuel_core.wind.field import WindFieldParams, build_wind_field
from refuel_drogue_node.hose_model import HoseDrogue
from refuel_drogue_node.hose_params import HoseDrogueParams, ReelParams
from refuel_sim_node.aircraft_params import RECEIVER
from scipy.linalg import lapack

from refuel_drogue_node import hose_kernels

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

#: Relative agreement required of the kernels [-]: a few ulps of float64.
RTOL = 1e-13
#: Links of the test hoses (the shipped hose has 20).
N_LINKS = 20
#: Link length of the test hoses [m].
LINK_M = 0.75
#: Airspeed of the test hoses [m/s] (the tanker's, paper Table 1).
AIRSPEED_MPS = 120.0
#: Node masses of the synthetic hose [kg] (about the shipped hose's link and drogue).
LINK_MASS_KG = 0.3
DROGUE_MASS_KG = 30.0
#: Drag factors of the synthetic hose (cross-flow and friction per link, drogue) [kg/m].
DRAG_FACTORS = (0.02, 0.003, 0.1)
#: Scatter of the synthetic wind [m/s] (the paper's sigma_w).
GUST_MPS = 3.0
#: Control period of the engaged runs [s] (the lockstep graph's 50 Hz).
DT_S = 0.02
#: Steps of an engaged run: about 1 s of approach at 1 m/s from 1 m behind the drogue, then the
#: probe pushes the drogue 3 m forward (links go slack after about 2 m in the shared field).
RUN_STEPS = 200
#: The receiver's probe tip ahead of its CG [m] (its geometry).
PROBE_AHEAD_OF_CG_M = float(RECEIVER.geometry.probe_tip_body_m[0])
#: Absolute agreement of the link tensions [N]: a tension is 2 mu |d| / h, so the rounding of
#: mu (relative 1e-16 of the largest multiplier) shows up on the smallest tensions.
TENSION_ATOL_N = 1e-9


def _rowdot(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.add.reduce(a * b, axis=1)


def _mask_system(
    active: BoolArray, sub: FloatArray, diag: FloatArray, sup: FloatArray, rhs: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    if active.all():
        return sub, diag, sup, rhs
    pair = active[1:] & active[:-1]
    return (
        np.where(pair, sub, 0.0),
        np.where(active, diag, 1.0),
        np.where(pair, sup, 0.0),
        np.where(active, rhs, 0.0),
    )


def ref_aero_forces(
    x: FloatArray, v: FloatArray, wind: FloatArray, weight: FloatArray, kn_link: float,
    kt_link: float, kd: float,
) -> FloatArray:
    u = wind - v
    u_link = 0.5 * (u[1:] + u[:-1])
    d = x[1:] - x[:-1]
    e = d / np.sqrt(_rowdot(d, d))[:, None]
    ut = _rowdot(u_link, e)
    un_vec = u_link - ut[:, None] * e
    un = np.sqrt(_rowdot(un_vec, un_vec))
    drag = (kn_link * un)[:, None] * un_vec + (kt_link * np.abs(ut) * ut)[:, None] * e
    forces = weight.copy()
    half = 0.5 * drag
    forces[:-1] += half
    forces[1:] += half
    u_d = u[-1]
    forces[-1] += kd * math.sqrt(float(u_d @ u_d)) * u_d
    return forces


def ref_shake(
    x_pred: FloatArray, d_old: FloatArray, l_new: float, w: FloatArray, active: BoolArray,
    lam_start: FloatArray, shake_tol: float, max_iterations: int,
) -> tuple[FloatArray, FloatArray] | None:
    w_mid = w[1:-1]
    w_sum = w[:-1] + w[1:]
    w_up = w[:-1, None]
    w_lo = w[1:, None]
    d_lo, d_hi = d_old[:-1], d_old[1:]
    all_active = bool(active.all())
    x = x_pred.copy()
    lam_total = lam_start.copy()
    l2 = l_new * l_new
    tol = shake_tol * l2
    for _ in range(max_iterations):
        dd = x[1:] - x[:-1]
        g = _rowdot(dd, dd) - l2
        if not all_active:
            g = np.where(active, g, 0.0)
        if np.abs(g).max() < tol:
            return x, lam_total
        diag = -w_sum * _rowdot(dd, d_old)
        sub = w_mid * _rowdot(dd[1:], d_lo)
        sup = w_mid * _rowdot(dd[:-1], d_hi)
        rhs = -0.5 * g
        if not all_active:
            sub, diag, sup, rhs = _mask_system(active, sub, diag, sup, rhs)
        _, _, _, lam, info = lapack.dgtsv(sub, diag, sup, rhs, 1, 1, 1, 1)
        if info != 0:
            return None
        push = lam[:, None] * d_old
        x[:-1] += w_up * push
        x[1:] -= w_lo * push
        lam_total += lam
    return None


def ref_rattle_positions(
    x: FloatArray, v: FloatArray, forces: FloatArray, w: FloatArray, tension: FloatArray,
    active_prev: BoolArray, h: float, attach: FloatArray, engaged: bool, probe: FloatArray,
    l_old: float, l_new: float, taut_tol: float, shake_tol: float, max_iterations: int,
    slack_passes: int,
) -> tuple[FloatArray, BoolArray] | None:
    x_pred = x + h * v + (0.5 * h * h) * (w[:, None] * forces)
    x_pred[0] = attach
    if engaged:
        x_pred[-1] = probe
    d_old = x[1:] - x[:-1]
    len2_old = _rowdot(d_old, d_old)
    active = active_prev | (len2_old >= (l_old * l_old) * (1.0 - taut_tol))
    lam_warm = tension * (0.5 * h * h) / np.sqrt(len2_old)
    push = lam_warm[:, None] * d_old
    x_pred[:-1] += w[:-1, None] * push
    x_pred[1:] -= w[1:, None] * push
    solved = None
    for _ in range(slack_passes):
        solved = ref_shake(x_pred, d_old, l_new, w, active, lam_warm, shake_tol, max_iterations)
        if solved is None:
            return None
        x_new, lam = solved
        compressed = active & (lam < 0.0)
        if active.all() and not compressed.any():
            break
        dd = x_new[1:] - x_new[:-1]
        stretched = ~active & (_rowdot(dd, dd) > l_new * l_new)
        if not compressed.any() and not stretched.any():
            break
        active = (active & ~compressed) | stretched
        undo = np.where(compressed, lam_warm, 0.0)[:, None] * d_old
        x_pred[:-1] -= w[:-1, None] * undo
        x_pred[1:] += w[1:, None] * undo
        lam_warm = np.where(compressed, 0.0, lam_warm)
    assert solved is not None
    return solved[0], active


def ref_project_velocities(
    x: FloatArray, v: FloatArray, w: FloatArray, l_new: float, ldot: float, active: BoolArray,
    h: float,
) -> tuple[FloatArray, FloatArray] | None:
    d = x[1:] - x[:-1]
    dv = v[1:] - v[:-1]
    rhs = l_new * ldot - _rowdot(d, dv)
    len2 = _rowdot(d, d)
    diag = -(w[:-1] + w[1:]) * len2
    cross = w[1:-1] * _rowdot(d[1:], d[:-1])
    sub, sup = cross, cross.copy()
    if not active.all():
        sub, diag, sup, rhs = _mask_system(active, sub, diag, sup, rhs)
    _, _, _, mu, info = lapack.dgtsv(sub, diag, sup, rhs, 1, 1, 1, 1)
    if info != 0:
        return None
    push = mu[:, None] * d
    v_new = v.copy()
    v_new[:-1] += w[:-1, None] * push
    v_new[1:] -= w[1:, None] * push
    tension = (2.0 / h) * mu * np.sqrt(len2)
    return v_new, tension


def _hose(rng: np.random.Generator) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """A trailing hose: positions (N+1, 3) [m] with links of LINK_M in scattered directions,
    velocities (N+1, 3) about the tanker's with gust-sized scatter [m/s], inverse masses (N+1,)
    [1/kg] (the attach mass prescribed) and weights (N+1, 3) [N]."""
    e = np.array([-1.0, 0.0, 0.3]) + rng.normal(scale=0.2, size=(N_LINKS, 3))
    e /= np.linalg.norm(e, axis=1)[:, None]
    x = np.vstack([np.zeros(3), np.cumsum(LINK_M * e, axis=0)])
    v = np.array([AIRSPEED_MPS, 0.0, 0.0]) + rng.normal(scale=0.5, size=(N_LINKS + 1, 3))
    m = np.full(N_LINKS + 1, LINK_MASS_KG)
    m[-1] = DROGUE_MASS_KG
    w = 1.0 / m
    w[0] = 0.0
    return x, v, w, m[:, None] * np.array([0.0, 0.0, G0_MPS2])


@pytest.mark.parametrize("seed", range(5))
def test_solve_tridiagonal_equals_lapack_dgtsv(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for scale in (0.1, 1.0, 10.0):  # small diagonals force row interchanges
        sub, sup = rng.normal(size=N_LINKS - 1), rng.normal(size=N_LINKS - 1)
        diag, rhs = scale * rng.normal(size=N_LINKS), rng.normal(size=N_LINKS)
        _, _, _, expected, info = lapack.dgtsv(sub, diag, sup, rhs)
        got = rhs.copy()
        assert hose_kernels.solve_tridiagonal(sub.copy(), diag.copy(), sup.copy(), got)
        assert info == 0
        np.testing.assert_array_equal(got, expected)


def test_solve_tridiagonal_reports_a_singular_matrix() -> None:
    diag = np.array([1.0, 0.0, 1.0])
    zeros = np.zeros(2)
    assert not hose_kernels.solve_tridiagonal(zeros.copy(), diag, zeros.copy(), np.ones(3))


@pytest.mark.parametrize("seed", range(5))
def test_aero_forces_matches_numpy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    x, v, _, weight = _hose(rng)
    wind = rng.normal(scale=GUST_MPS, size=x.shape)
    out = np.empty_like(x)
    hose_kernels.aero_forces(x, v, wind, weight, *DRAG_FACTORS, out)
    expected = ref_aero_forces(x, v, wind, weight, *DRAG_FACTORS)
    np.testing.assert_allclose(out, expected, rtol=RTOL, atol=0.0)


def _receiver(t_s: float, probe_ned_m: FloatArray, vel_ned_mps: FloatArray) -> AircraftState:
    """A level receiver flying north whose probe tip is at ``probe_ned_m``."""
    return AircraftState(
        t_s=t_s, pos_ned_m=probe_ned_m - np.array([PROBE_AHEAD_OF_CG_M, 0.0, 0.0]),
        vel_ned_mps=vel_ned_mps, vel_body_mps=vel_ned_mps, euler_rad=np.zeros(3),
        rates_body_radps=np.zeros(3), airspeed_mps=float(np.linalg.norm(vel_ned_mps)),
        alpha_rad=0.0, beta_rad=0.0, surfaces_rad=np.zeros(3), throttle=0.5,
        wind_ned_mps=np.zeros(3), probe_tip_ned_m=probe_ned_m,
    )


#: The kernels themselves (the engaged runs replace the module's names by spies).
KERNELS = {name: getattr(hose_kernels, name) for name in ("rattle_positions", "rattle_velocities")}


def _engaged_run(monkeypatch: pytest.MonkeyPatch, reel: bool) -> list[tuple[str, tuple[Any, ...]]]:
    """Every kernel call of a hose in the shared field (wake and paper turbulence) whose drogue
    a probe captures at 1 m/s and then pushes forward (slack links; reel take-up if ``reel``):
    (kernel name, copies of its arguments before the call)."""
    calls: list[tuple[str, tuple[Any, ...]]] = []
    for name, kernel in KERNELS.items():

        def spy(*args: object, _kernel: Any = kernel, _name: str = name) -> bool:
            calls.append((_name, tuple(a.copy() if isinstance(a, np.ndarray) else a
                                       for a in args)))
            return bool(_kernel(*args))

        monkeypatch.setattr(hose_kernels, name, spy)
    tanker = TankerTrack()
    hose = HoseDrogue(
        HoseDrogueParams(reel=ReelParams(enabled=reel)),
        build_wind_field(WindFieldParams(), tanker), tanker,
    )
    hose.reset(0.0)
    probe0 = hose.state().pos_ned_m + 1.0 * hose.drogue_axis_ned()
    vel = tanker.velocity_ned_mps - 1.0 * hose.drogue_axis_ned()
    slack = 0
    for k in range(RUN_STEPS):
        t = (k + 1) * DT_S
        hose.tick(t, _receiver(t, probe0 + vel * t, vel))
        slack = max(slack, hose.slack_links)
    assert hose.engaged and slack > 0 and hose.numerical_faults == 0
    return calls


@pytest.mark.parametrize("reel", [False, True])
def test_rattle_matches_numpy_in_an_engaged_run(
    monkeypatch: pytest.MonkeyPatch, reel: bool
) -> None:
    """Both halves of every substep of a real run (taut, then slack links after contact)."""
    calls = _engaged_run(monkeypatch, reel)
    assert len(calls) >= 2 * RUN_STEPS
    for name, args in calls:
        if name == "rattle_positions":
            (x, v, forces, w, tension, active_prev, h, attach, engaged, probe, l_old, l_new,
             taut_tol, shake_tol, iterations, passes, x_out, active_out) = args
            ref = ref_rattle_positions(x, v, forces, w, tension, active_prev, h, attach,
                                       engaged, probe, l_old, l_new, taut_tol, shake_tol,
                                       iterations, passes)
            assert ref is not None
            assert KERNELS["rattle_positions"](*args)
            np.testing.assert_array_equal(active_out, ref[1])
            np.testing.assert_allclose(x_out, ref[0], rtol=RTOL, atol=0.0)
        else:
            (x, x_new, v, wind, weight, w, kn_link, kt_link, kd, h, v_attach, engaged, v_probe,
             l_new, ldot, active, forces_out, v_out, tension_out) = args
            v_half = (x_new - x) * (1.0 / h)
            v_half[0] = v_attach
            if engaged:
                v_half[-1] = v_probe
            forces_ref = ref_aero_forces(x_new, 2.0 * v_half - v, wind, weight, kn_link,
                                         kt_link, kd)
            v_unc = v_half + (0.5 * h) * (w[:, None] * forces_ref)
            v_unc[0] = v_attach
            if engaged:
                v_unc[-1] = v_probe
            proj = ref_project_velocities(x_new, v_unc, w, l_new, ldot, active, h)
            assert proj is not None
            tension_ref = np.maximum(proj[1], 0.0)
            tension_ref[~active] = 0.0
            assert KERNELS["rattle_velocities"](*args)
            np.testing.assert_allclose(forces_out, forces_ref, rtol=RTOL, atol=0.0)
            np.testing.assert_allclose(v_out, proj[0], rtol=RTOL, atol=0.0)
            np.testing.assert_allclose(tension_out, tension_ref, rtol=RTOL, atol=TENSION_ATOL_N)


def ref_march_equilibrium(
    u_nodes: FloatArray, e_guess: FloatArray, masses: FloatArray, gravity: FloatArray,
    kn_link: float, kt_link: float, kd: float, inner_iterations: int, direction_tol: float,
) -> tuple[FloatArray, FloatArray, float]:
    def link_drag(u_link: FloatArray, e: FloatArray) -> FloatArray:
        ut = float(u_link @ e)
        un_vec = u_link - ut * e
        un = math.sqrt(float(un_vec @ un_vec))
        out: FloatArray = kn_link * un * un_vec + kt_link * abs(ut) * ut * e
        return out

    n = e_guess.shape[0]
    u_link = 0.5 * (u_nodes[1:] + u_nodes[:-1])
    e = e_guess.copy()
    tensions = np.zeros(n)
    u_d = u_nodes[-1]
    drogue_drag = kd * math.sqrt(float(u_d @ u_d)) * u_d
    below = masses[-1] * gravity + drogue_drag
    for k in range(n - 1, -1, -1):
        t_vec = below
        for _ in range(inner_iterations):
            t_vec = below + 0.5 * link_drag(u_link[k], e[k])
            e_new = t_vec / math.sqrt(float(t_vec @ t_vec))
            change = float(np.max(np.abs(e_new - e[k])))
            e[k] = e_new
            if change < direction_tol:
                break
        tensions[k] = math.sqrt(float(t_vec @ t_vec))
        below = below + link_drag(u_link[k], e[k]) + (masses[k] * gravity if k > 0 else 0.0)
    return e, tensions, float(np.linalg.norm(drogue_drag))


def test_march_equilibrium_equals_numpy_at_a_reset(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every march of a reset in the shared field (calm and wind outer iterations)."""
    kernel: Any = hose_kernels.march_equilibrium
    calls: list[tuple[Any, ...]] = []

    def spy(*args: Any) -> float:
        calls.append(tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args))
        return float(kernel(*args))

    monkeypatch.setattr(hose_kernels, "march_equilibrium", spy)
    tanker = TankerTrack()
    hose = HoseDrogue(HoseDrogueParams(), build_wind_field(WindFieldParams(), tanker), tanker)
    hose.reset(0.0)
    assert len(calls) > 2
    for args in calls:
        e_out, tensions_out = np.empty_like(args[1]), np.empty(args[1].shape[0])
        drag = kernel(*args[:-2], e_out, tensions_out)
        e, tensions, drag_ref = ref_march_equilibrium(*args[:-2])
        np.testing.assert_array_equal(e_out, e)
        np.testing.assert_array_equal(tensions_out, tensions)
        assert drag == drag_ref
