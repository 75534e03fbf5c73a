"""Compiled evaluation of the shared wind field's sources (Numba, machine code cached).

The physics and the derivations are in :mod:`refuel_core.wind.wake` (Burnham-Hallock vortex
pair) and :mod:`refuel_core.wind.dryden` (frozen Dryden turbulence); their
``velocity_ned_mps_prevalidated`` methods call these kernels, the single implementation of the
per-point arithmetic. The linear maps are BLAS products (``np.dot``, as NumPy's ``@`` is), so the
results are the NumPy formulation's to the bit (``test/test_wind_kernels.py`` keeps that
formulation as the reference).

Why compiled: the hose-drogue samples the field at its 21 masses every substep and the plant at
its wing stations every step; interpreted, each source's evaluation was 15-20 small NumPy calls
(30-40 us), most of the field's cost (issue 19's profile).

Numba caches the machine code beside this file (``cache=True``, as
:mod:`refuel_sim_node.rigid_body_equations` does); :func:`compile_kernels` loads or compiles it
once per process.

Arrays: points (N, 3) NED [m] and velocities (N, 3) NED [m/s], float64, C-contiguous.
"""

from __future__ import annotations

import math
import threading
from typing import Any

import numba
import numpy as np


@numba.njit(cache=True)
def dryden_velocity(pts: Any, dir_grid: Any, table: Any, mask: int, out: Any) -> None:
    """Frozen turbulence at ``pts`` into ``out``: the along-track grid coordinate
    x = pts . dir_grid (dir_grid (3,): the track direction over the grid spacing [1/m]) and a
    linear interpolation in ``table`` (n, 6): the NED value at node floor(x) (columns 0-2) plus
    the step to the next node (columns 3-5) times the fraction; ``mask`` = n - 1 wraps the
    period (n a power of two)."""
    # NumPy's ``@`` takes one point as a dot product (ddot), more as a matrix-vector product.
    x = np.dot(pts, dir_grid) if pts.shape[0] != 1 else np.array([np.dot(pts[0], dir_grid)])
    for p in range(pts.shape[0]):
        i = math.floor(x[p])
        frac = x[p] - i
        row = int(i) & mask
        for j in range(3):
            out[p, j] = table[row, j] + table[row, 3 + j] * frac


@numba.njit(cache=True)
def wake_velocity(pts: Any, lin: Any, offset: Any, onset_length_m: float, inv_onset_m: float,
                  rc2_m2: float, signed_gamma_over_2pi: Any, terms_to_ned: Any) -> Any:
    """Vortex-pair velocity (N, 3) NED [m/s] at ``pts``.

    ``lin`` (3, 5) and ``offset`` (5,) make the affine map q = pts lin + offset to the columns
    [d, -dz, dy port, -dz, dy starboard] (d: distance behind the wing [m]; dz, dy: height above
    and offset left of each core [m]); each core induces k (-dz, dy) in (left, up) with
    k = s(d) Gamma / (2 pi (r^2 + rc^2)), ``signed_gamma_over_2pi`` (2,) [m^2/s] the signed
    Gamma / 2 pi per core, s the C^1 smoothstep onset 3u^2 - 2u^3 of u = d / onset (1 beyond
    ``onset_length_m``), ``rc2_m2`` the squared core radius; ``terms_to_ned`` (4, 3) sums the
    two cores' (left, up) terms into NED."""
    n = pts.shape[0]
    q = np.dot(pts, lin)
    d_min = math.inf
    for p in range(n):
        for j in range(5):
            q[p, j] += offset[j]
        d_min = min(d_min, q[p, 0])
    terms = np.empty((n, 4))
    onset = d_min >= onset_length_m
    for p in range(n):
        weight = 1.0
        if not onset:
            u = min(max(q[p, 0] * inv_onset_m, 0.0), 1.0)
            weight = (u * u) * (3.0 - 2.0 * u)
        for core in range(2):
            a = q[p, 1 + 2 * core]
            b = q[p, 2 + 2 * core]
            r2_rc2 = (a * a + b * b) + rc2_m2
            if onset:
                k = signed_gamma_over_2pi[core] / r2_rc2
            else:
                k = weight * signed_gamma_over_2pi[core] / r2_rc2
            terms[p, 2 * core] = k * a
            terms[p, 2 * core + 1] = k * b
    return np.dot(terms, terms_to_ned)


_compiled = threading.Event()
_compile_lock = threading.Lock()


def compile_kernels() -> None:
    """Compile (or load from Numba's cache) both kernels' one specialisation, once per process
    (float64 C-contiguous arrays, float and int scalars)."""
    if _compiled.is_set():
        return
    with _compile_lock:
        if _compiled.is_set():
            return
        pts = np.zeros((1, 3))
        dryden_velocity(pts, np.zeros(3), np.zeros((2, 6)), 1, np.empty((1, 3)))
        wake_velocity(pts, np.zeros((3, 5)), np.zeros(5), 1.0, 1.0, 1.0, np.ones(2),
                      np.zeros((4, 3)))
        _compiled.set()
