"""Compiled kernels of the hose-drogue's RATTLE substep (:mod:`refuel_drogue_node.hose_model`).

The model, its equations and its sources are documented in :mod:`refuel_drogue_node.hose_model`;
this module holds the single implementation of the per-substep arithmetic, compiled by Numba:

* :func:`aero_forces` - gravity, cross-flow/skin-friction drag split to the link ends, drogue
  drag (the hose's force model);
* :func:`rattle_positions` - RATTLE's position half (prediction, warm start, Newton-SHAKE on the
  tridiagonal constraint system, active-set passes for slack links);
* :func:`rattle_velocities` - RATTLE's velocity half (second half-kick, velocity projection,
  link tensions);
* :func:`solve_tridiagonal` - Gaussian elimination with partial pivoting, the algorithm of
  LAPACK's ``dgtsv`` (Anderson et al., *LAPACK Users' Guide*, 3rd ed., SIAM 1999);
* :func:`march_equilibrium` - the static equilibrium's march from the drogue to the attach
  point (a run's start: about 1,000 small fixed-point iterations).

Why compiled: interpreted, one substep is about 60 NumPy calls on (21, 3) arrays and two or three
LAPACK calls; their per-call overhead, not the arithmetic, was most of the hose's 0.2 ms per
control period (issue 19's profile). The kernels evaluate the same expressions in the same order
as the NumPy formulation they replace (``test/test_hose_kernels.py`` keeps that formulation as
the reference and compares), so trajectories agree to rounding.

Numba caches the machine code beside this file (``cache=True``, as
:mod:`refuel_sim_node.rigid_body_equations` does); :func:`compile_kernels` loads or compiles
every specialisation once per process, before a run's first tick.

Array conventions: positions and velocities (N+1, 3) NED [m], [m/s], float64, C-contiguous;
link quantities (N,); inverse masses ``w`` (N+1,) [1/kg] (zero for a prescribed mass).
"""

from __future__ import annotations

import math
import threading
from typing import Any

import numba
import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


@numba.njit(cache=True)
def solve_tridiagonal(sub: Any, diag: Any, sup: Any, rhs: Any) -> bool:
    """Solve the tridiagonal system (sub (K-1,), diag (K,), sup (K-1,)) x = rhs (K,) in place:
    ``rhs`` becomes x, the three diagonals are overwritten. Partial pivoting as LAPACK's
    ``dgtsv`` for one right-hand side; False when the matrix is exactly singular."""
    n = diag.shape[0]
    if n == 0:
        return True
    # dgtsv keeps the second superdiagonal an interchange creates in DL; here it has its own.
    dl = sub
    du2 = np.zeros(max(n - 2, 0))
    for i in range(n - 1):
        if abs(diag[i]) >= abs(dl[i]):
            if diag[i] == 0.0:
                return False
            fact = dl[i] / diag[i]
            diag[i + 1] = diag[i + 1] - fact * sup[i]
            rhs[i + 1] = rhs[i + 1] - fact * rhs[i]
            if i < n - 2:
                du2[i] = 0.0
        else:
            fact = diag[i] / dl[i]
            diag[i] = dl[i]
            temp = diag[i + 1]
            diag[i + 1] = sup[i] - fact * temp
            if i < n - 2:
                du2[i] = sup[i + 1]
                sup[i + 1] = -fact * du2[i]
            sup[i] = temp
            temp = rhs[i]
            rhs[i] = rhs[i + 1]
            rhs[i + 1] = temp - fact * rhs[i + 1]
    if diag[n - 1] == 0.0:
        return False
    rhs[n - 1] = rhs[n - 1] / diag[n - 1]
    if n > 1:
        rhs[n - 2] = (rhs[n - 2] - sup[n - 2] * rhs[n - 1]) / diag[n - 2]
    for i in range(n - 3, -1, -1):
        rhs[i] = (rhs[i] - sup[i] * rhs[i + 1] - du2[i] * rhs[i + 2]) / diag[i]
    return True


@numba.njit(cache=True)
def mask_inactive(active: Any, sub: Any, diag: Any, sup: Any, rhs: Any) -> None:
    """Replace the rows and columns of inactive links by the identity (their multiplier is 0)."""
    n = diag.shape[0]
    for k in range(n):
        if not active[k]:
            diag[k] = 1.0
            rhs[k] = 0.0
    for k in range(n - 1):
        if not (active[k + 1] and active[k]):
            sub[k] = 0.0
            sup[k] = 0.0


@numba.njit(cache=True)
def aero_forces(x: Any, v: Any, wind: Any, weight: Any, kn_link: float, kt_link: float,
                kd: float, out: Any) -> None:
    """External forces (N+1, 3) [N] into ``out``: ``weight`` (N+1, 3) [N], hose drag split half
    to each link end, drogue drag. ``kn_link`` and ``kt_link`` are the cross-flow and friction
    factors of one link of the current length [kg/m]; ``kd`` the drogue's [kg/m]."""
    n = x.shape[0] - 1
    half = np.empty((n, 3))
    for k in range(n):
        u0 = wind[k + 1, 0] - v[k + 1, 0]
        u1 = wind[k + 1, 1] - v[k + 1, 1]
        u2 = wind[k + 1, 2] - v[k + 1, 2]
        l0 = 0.5 * ((wind[k, 0] - v[k, 0]) + u0)
        l1 = 0.5 * ((wind[k, 1] - v[k, 1]) + u1)
        l2 = 0.5 * ((wind[k, 2] - v[k, 2]) + u2)
        d0 = x[k + 1, 0] - x[k, 0]
        d1 = x[k + 1, 1] - x[k, 1]
        d2 = x[k + 1, 2] - x[k, 2]
        length = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        e0 = d0 / length
        e1 = d1 / length
        e2 = d2 / length
        ut = l0 * e0 + l1 * e1 + l2 * e2
        n0 = l0 - ut * e0
        n1 = l1 - ut * e1
        n2 = l2 - ut * e2
        un = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        cn = kn_link * un
        ct = kt_link * abs(ut) * ut
        half[k, 0] = 0.5 * (cn * n0 + ct * e0)
        half[k, 1] = 0.5 * (cn * n1 + ct * e1)
        half[k, 2] = 0.5 * (cn * n2 + ct * e2)
    # Each link's half to its upper end first, then to its lower end (the reference's order).
    for i in range(n + 1):
        for j in range(3):
            out[i, j] = weight[i, j]
    for k in range(n):
        for j in range(3):
            out[k, j] += half[k, j]
    for k in range(n):
        for j in range(3):
            out[k + 1, j] += half[k, j]
    u_d = np.empty(3)
    for j in range(3):
        u_d[j] = wind[n, j] - v[n, j]
    # |u|^2 by BLAS ddot, as NumPy's ``u @ u`` (its rounding, not a plain sum's).
    c = kd * math.sqrt(np.dot(u_d, u_d))
    for j in range(3):
        out[n, j] += c * u_d[j]


@numba.njit(cache=True)
def _shake(x: Any, d_old: Any, l_new: float, w: Any, active: Any, lam_total: Any, tol: float,
           max_iterations: int) -> bool:
    """Newton-SHAKE in place on ``x`` (the prediction, already holding the correction of the
    multipliers in ``lam_total``), accumulating into ``lam_total``; False when it fails.

    Row k of the linearised system (D = current link, d = link at the start of the step):
    w_k (D_k.d_{k-1}) lam_{k-1} - (w_k + w_{k+1}) (D_k.d_k) lam_k + w_{k+1} (D_k.d_{k+1})
    lam_{k+1} = -(|D_k|^2 - l^2) / 2."""
    n = d_old.shape[0]
    l2 = l_new * l_new
    dd = np.empty((n, 3))
    g = np.empty(n)
    diag = np.empty(n)
    sub = np.empty(max(n - 1, 0))
    sup = np.empty(max(n - 1, 0))
    for _ in range(max_iterations):
        worst = 0.0
        finite = True
        for k in range(n):
            for j in range(3):
                dd[k, j] = x[k + 1, j] - x[k, j]
            gk = (dd[k, 0] * dd[k, 0] + dd[k, 1] * dd[k, 1] + dd[k, 2] * dd[k, 2]) - l2
            if not active[k]:
                gk = 0.0
            g[k] = gk
            worst = max(worst, abs(gk))
            # A NaN residual never converges (NumPy's max propagates it).
            finite = finite and not math.isnan(gk)
        if finite and worst < tol:
            return True
        for k in range(n):
            diag[k] = -(w[k] + w[k + 1]) * (
                dd[k, 0] * d_old[k, 0] + dd[k, 1] * d_old[k, 1] + dd[k, 2] * d_old[k, 2])
            g[k] = -0.5 * g[k]
        for k in range(n - 1):
            sub[k] = w[k + 1] * (dd[k + 1, 0] * d_old[k, 0] + dd[k + 1, 1] * d_old[k, 1]
                                 + dd[k + 1, 2] * d_old[k, 2])
            sup[k] = w[k + 1] * (dd[k, 0] * d_old[k + 1, 0] + dd[k, 1] * d_old[k + 1, 1]
                                 + dd[k, 2] * d_old[k + 1, 2])
        mask_inactive(active, sub, diag, sup, g)
        if not solve_tridiagonal(sub, diag, sup, g):
            return False
        for k in range(n):
            for j in range(3):
                x[k, j] += w[k] * (g[k] * d_old[k, j])
        for k in range(n):
            for j in range(3):
                x[k + 1, j] -= w[k + 1] * (g[k] * d_old[k, j])
            lam_total[k] += g[k]
    return False


@numba.njit(cache=True)
def rattle_positions(x: Any, v: Any, forces: Any, w: Any, tension: Any, active_prev: Any,
                     h: float, attach_next: Any, engaged: bool, probe_next: Any,
                     l_old: float, l_new: float, taut_tol: float, shake_tol: float,
                     shake_max_iterations: int, slack_max_passes: int,
                     x_out: Any, active_out: Any) -> bool:
    """RATTLE's position half of one substep h [s]: x' (N+1, 3) into ``x_out`` and the links
    held taut (N,) into ``active_out``; False when SHAKE fails (outputs then meaningless).

    Prediction x + h v + h^2/2 M^-1 F with the attach point (and an engaged drogue, at
    ``probe_next``) placed at t+h; links taut at the start (within ``taut_tol``) or already
    active are constrained to ``l_new``; the previous ``tension`` (N,) [N] warm-starts the
    multipliers (lambda = T h^2 / (2 |d|)); a link whose multiplier comes out compressive is
    released, a released link stretched beyond ``l_new`` taken back, up to
    ``slack_max_passes`` passes. ``shake_tol`` is relative to l_new^2."""
    n = tension.shape[0]
    half_h2 = 0.5 * h * h
    x_pred = np.empty((n + 1, 3))
    for i in range(n + 1):
        for j in range(3):
            x_pred[i, j] = x[i, j] + h * v[i, j] + half_h2 * (w[i] * forces[i, j])
    for j in range(3):
        x_pred[0, j] = attach_next[j]
        if engaged:
            x_pred[n, j] = probe_next[j]
    d_old = np.empty((n, 3))
    lam_warm = np.empty(n)
    taut2 = (l_old * l_old) * (1.0 - taut_tol)
    for k in range(n):
        for j in range(3):
            d_old[k, j] = x[k + 1, j] - x[k, j]
        len2 = d_old[k, 0] * d_old[k, 0] + d_old[k, 1] * d_old[k, 1] + d_old[k, 2] * d_old[k, 2]
        active_out[k] = active_prev[k] or len2 >= taut2
        lam_warm[k] = tension[k] * half_h2 / math.sqrt(len2)
    for k in range(n):
        for j in range(3):
            x_pred[k, j] += w[k] * (lam_warm[k] * d_old[k, j])
    for k in range(n):
        for j in range(3):
            x_pred[k + 1, j] -= w[k + 1] * (lam_warm[k] * d_old[k, j])
    tol = shake_tol * (l_new * l_new)
    lam = np.empty(n)
    compressed = np.empty(n, dtype=np.bool_)
    for _ in range(slack_max_passes):
        x_out[:, :] = x_pred
        lam[:] = lam_warm
        if not _shake(x_out, d_old, l_new, w, active_out, lam, tol, shake_max_iterations):
            return False
        all_active = True
        any_compressed = False
        for k in range(n):
            compressed[k] = active_out[k] and lam[k] < 0.0
            all_active = all_active and active_out[k]
            any_compressed = any_compressed or compressed[k]
        if all_active and not any_compressed:
            break
        any_stretched = False
        for k in range(n):
            if not active_out[k]:
                s0 = x_out[k + 1, 0] - x_out[k, 0]
                s1 = x_out[k + 1, 1] - x_out[k, 1]
                s2 = x_out[k + 1, 2] - x_out[k, 2]
                if s0 * s0 + s1 * s1 + s2 * s2 > l_new * l_new:
                    any_stretched = True
                    active_out[k] = True
        if not any_compressed and not any_stretched:
            break
        # Next pass from the prediction without the released links' warm multipliers.
        for k in range(n):
            if compressed[k]:
                active_out[k] = False
        for k in range(n):
            undo = lam_warm[k] if compressed[k] else 0.0
            for j in range(3):
                x_pred[k, j] -= w[k] * (undo * d_old[k, j])
        for k in range(n):
            undo = lam_warm[k] if compressed[k] else 0.0
            for j in range(3):
                x_pred[k + 1, j] += w[k + 1] * (undo * d_old[k, j])
        for k in range(n):
            if compressed[k]:
                lam_warm[k] = 0.0
    return True


@numba.njit(cache=True)
def project_velocities(x: Any, v: Any, w: Any, l_new: float, ldot: float, active: Any,
                       h: float, v_out: Any, tension_out: Any) -> bool:
    """Project ``v`` (N+1, 3) so that every active link's length rate is ``ldot`` [m/s]: the
    velocities into ``v_out``, the tensions 2 mu |d| / h (N,) [N] into ``tension_out``
    (meaningful when ``h`` is the step); False when the system is singular.

    Row k (symmetric tridiagonal in mu): w_k (d_k.d_{k-1}) mu_{k-1} - (w_k + w_{k+1}) |d_k|^2
    mu_k + w_{k+1} (d_k.d_{k+1}) mu_{k+1} = l ldot - d_k.(v_{k+1} - v_k)."""
    n = x.shape[0] - 1
    d = np.empty((n, 3))
    len2 = np.empty(n)
    mu = np.empty(n)
    diag = np.empty(n)
    sub = np.empty(max(n - 1, 0))
    sup = np.empty(max(n - 1, 0))
    for k in range(n):
        for j in range(3):
            d[k, j] = x[k + 1, j] - x[k, j]
        dv0 = v[k + 1, 0] - v[k, 0]
        dv1 = v[k + 1, 1] - v[k, 1]
        dv2 = v[k + 1, 2] - v[k, 2]
        mu[k] = l_new * ldot - (d[k, 0] * dv0 + d[k, 1] * dv1 + d[k, 2] * dv2)
        len2[k] = d[k, 0] * d[k, 0] + d[k, 1] * d[k, 1] + d[k, 2] * d[k, 2]
        diag[k] = -(w[k] + w[k + 1]) * len2[k]
    for k in range(n - 1):
        cross = w[k + 1] * (d[k + 1, 0] * d[k, 0] + d[k + 1, 1] * d[k, 1]
                            + d[k + 1, 2] * d[k, 2])
        sub[k] = cross
        sup[k] = cross
    mask_inactive(active, sub, diag, sup, mu)
    if not solve_tridiagonal(sub, diag, sup, mu):
        return False
    v_out[:, :] = v
    for k in range(n):
        for j in range(3):
            v_out[k, j] += w[k] * (mu[k] * d[k, j])
    for k in range(n):
        for j in range(3):
            v_out[k + 1, j] -= w[k + 1] * (mu[k] * d[k, j])
        tension_out[k] = (2.0 / h) * mu[k] * math.sqrt(len2[k])
    return True


@numba.njit(cache=True)
def rattle_velocities(x: Any, x_new: Any, v: Any, wind_new: Any, weight: Any, w: Any,
                      kn_link: float, kt_link: float, kd: float, h: float, v_attach: Any,
                      engaged: bool, v_probe: Any, l_new: float, ldot: float, active: Any,
                      forces_out: Any, v_out: Any, tension_out: Any) -> bool:
    """RATTLE's velocity half of one substep h [s] from x (N+1, 3) to x_new: v_half = (x_new -
    x) / h; forces at t+h from the velocity estimate 2 v_half - v into ``forces_out``; the second
    half-kick and the velocity projection into ``v_out``, tensions (N,) [N] clipped at zero and
    zero on slack links into ``tension_out``. Prescribed masses move at ``v_attach`` (and an
    engaged drogue at ``v_probe``). False when the projection fails or is not finite."""
    n = x.shape[0] - 1
    inv_h = 1.0 / h
    v_half = np.empty((n + 1, 3))
    for i in range(n + 1):
        for j in range(3):
            v_half[i, j] = (x_new[i, j] - x[i, j]) * inv_h
    for j in range(3):
        v_half[0, j] = v_attach[j]
        if engaged:
            v_half[n, j] = v_probe[j]
    v_est = np.empty((n + 1, 3))
    for i in range(n + 1):
        for j in range(3):
            v_est[i, j] = 2.0 * v_half[i, j] - v[i, j]
    aero_forces(x_new, v_est, wind_new, weight, kn_link, kt_link, kd, forces_out)
    half_h = 0.5 * h
    for i in range(n + 1):
        for j in range(3):
            v_half[i, j] = v_half[i, j] + half_h * (w[i] * forces_out[i, j])
    for j in range(3):
        v_half[0, j] = v_attach[j]
        if engaged:
            v_half[n, j] = v_probe[j]
    if not project_velocities(x_new, v_half, w, l_new, ldot, active, h, v_out, tension_out):
        return False
    for i in range(n + 1):
        for j in range(3):
            if not math.isfinite(v_out[i, j]):
                return False
    # A hose cannot push: compressive multipliers clip to zero, slack links carry none.
    for k in range(n):
        if tension_out[k] < 0.0 or not active[k]:
            tension_out[k] = 0.0
    return True


@numba.njit(cache=True)
def _link_drag(u_link: Any, e: Any, kn_link: float, kt_link: float) -> Any:
    """Drag (3,) [N] of one link of direction ``e`` (3,) in the relative air ``u_link`` (3,)."""
    ut = np.dot(u_link, e)
    un_vec = u_link - ut * e
    un = math.sqrt(np.dot(un_vec, un_vec))
    return kn_link * un * un_vec + kt_link * abs(ut) * ut * e


@numba.njit(cache=True)
def march_equilibrium(u_nodes: Any, e_guess: Any, masses: Any, gravity: Any, kn_link: float,
                      kt_link: float, kd: float, inner_iterations: int, direction_tol: float,
                      e_out: Any, tensions_out: Any) -> float:
    """Link directions (N, 3) into ``e_out`` and tensions (N,) [N] into ``tensions_out`` that
    balance the loads, marching from the drogue to the attach point; returns the drogue's drag
    [N]. ``u_nodes`` (N+1, 3): the steady relative air at each mass [m/s]; ``e_guess`` (N, 3):
    the first directions; ``masses`` (N+1,) [kg]; ``gravity`` (3,) [m/s^2] NED.

    Below link k the external loads sum to T_k e_k, which depends on e_k only through half the
    link's own drag: a fixed point in e_k, iterated until the direction changes by less than
    ``direction_tol`` (at most ``inner_iterations`` times). Dot products are BLAS's, as NumPy's
    ``@`` on vectors."""
    n = e_guess.shape[0]
    e_out[:, :] = e_guess
    u_d = u_nodes[n].copy()
    drogue_drag = kd * math.sqrt(np.dot(u_d, u_d)) * u_d
    below = masses[n] * gravity + drogue_drag
    for k in range(n - 1, -1, -1):
        u_link = 0.5 * (u_nodes[k + 1] + u_nodes[k])
        t_vec = below
        for _ in range(inner_iterations):
            t_vec = below + 0.5 * _link_drag(u_link, e_out[k].copy(), kn_link, kt_link)
            e_new = t_vec / math.sqrt(np.dot(t_vec, t_vec))
            change = np.max(np.abs(e_new - e_out[k]))
            e_out[k] = e_new
            if change < direction_tol:
                break
        tensions_out[k] = math.sqrt(np.dot(t_vec, t_vec))
        link_drag = _link_drag(u_link, e_out[k].copy(), kn_link, kt_link)
        below = below + link_drag
        if k > 0:
            below = below + masses[k] * gravity
    return math.sqrt(np.dot(drogue_drag, drogue_drag))


_compiled = threading.Event()
_compile_lock = threading.Lock()


def compile_kernels() -> None:
    """Compile (or load from Numba's cache) every kernel's one specialisation, once per
    process (float64 C-contiguous arrays, bool masks, float and int scalars)."""
    if _compiled.is_set():
        return
    with _compile_lock:
        if _compiled.is_set():
            return
        n = 2
        x = np.zeros((n + 1, 3))
        x[:, 0] = np.arange(n + 1, dtype=np.float64)
        zeros3 = np.zeros((n + 1, 3))
        w = np.ones(n + 1)
        links = np.zeros(n)
        active = np.ones(n, dtype=np.bool_)
        point = np.zeros(3)
        aero_forces(x, zeros3, zeros3, zeros3, 1.0, 1.0, 1.0, np.empty((n + 1, 3)))
        rattle_positions(x, zeros3, zeros3, w, links, active, 1.0, point, False, point, 1.0,
                         1.0, 0.0, 1.0, 1, 1, np.empty((n + 1, 3)), np.empty(n, dtype=np.bool_))
        rattle_velocities(x, x, zeros3, zeros3, zeros3, w, 1.0, 1.0, 1.0, 1.0, point, False,
                          point, 1.0, 0.0, active, np.empty((n + 1, 3)), np.empty((n + 1, 3)),
                          np.empty(n))
        solve_tridiagonal(np.ones(n - 1), np.ones(n), np.zeros(n - 1), np.ones(n))
        march_equilibrium(zeros3 + 1.0, x[1:] - x[:-1], w, point, 1.0, 1.0, 1.0, 1, 0.0,
                          np.empty((n, 3)), np.empty(n))
        _compiled.set()
