"""The compiled state equations against the same source interpreted by NumPy.

``state_derivatives`` is written once; Numba compiles it for points, rows and complex-step
Jacobians. Interpreted on arrays it is an independent evaluation (NumPy's vectorised ufuncs, not
LLVM's scalar code), so the two must agree to rounding, for float and complex inputs alike.
"""

from __future__ import annotations

import numpy as np
import pytest
from refuel_sim_node.rigid_body_equations import (
    N_INPUTS,
    N_STATES,
    airframe_constants,
    body_to_ned_elements,
    body_to_ned_many,
    compile_kernels,
    complex_step_jacobians,
    derivatives_point,
    derivatives_rows,
    state_derivatives,
)
from refuel_sim_node.rigid_body_model import COMPLEX_STEP, RigidBodyModel

#: Relative agreement of compiled and interpreted evaluations: a few ulps of the largest term
#: (thrust over mass, rates times inertia) after ~250 operations.
REL_TOL = 1e-12


@pytest.fixture(scope="module")
def model() -> RigidBodyModel:
    return RigidBodyModel()


def _random_rows(rng: np.random.Generator, model: RigidBodyModel, k: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """k states around level flight at 120 m/s (u_a > 0), inputs, winds and wake rates."""
    x = np.zeros((k, N_STATES))
    x[:, 0] = rng.uniform(90.0, 150.0, k)
    x[:, 1:3] = rng.normal(0.0, 5.0, (k, 2))
    x[:, 3:6] = rng.normal(0.0, 0.3, (k, 3))
    x[:, 6:9] = rng.normal(0.0, 100.0, (k, 3))
    x[:, 9:12] = rng.normal(0.0, 0.4, (k, 3))
    x[:, 12] = rng.uniform(0.0, model.aircraft.propulsion.max_thrust_n, k)
    u = np.column_stack([rng.normal(0.0, 0.2, (k, 3)), rng.uniform(0.0, 1.0, k)])
    wind = rng.normal(0.0, 4.0, (k, 3))
    wake = rng.normal(0.0, 0.1, k)
    return x, u, wind, wake


def _interpreted(model: RigidBodyModel, x: np.ndarray, u: np.ndarray, wind: np.ndarray,
                 wake: np.ndarray) -> np.ndarray:
    c = airframe_constants(model.aircraft, model.density_kgpm3, model.gravity_mps2)
    out = state_derivatives(c, *(x[:, i] for i in (0, 1, 2, 3, 4, 5, 9, 10, 11, 12)),
                            *(u[:, j] for j in range(N_INPUTS)), wind[:, 0], wind[:, 1],
                            wind[:, 2], wake)
    return np.stack(out, axis=1)


def _close(compiled: np.ndarray, reference: np.ndarray) -> None:
    scale = np.maximum(np.abs(reference), 1.0)
    assert np.all(np.abs(compiled - reference) <= REL_TOL * scale)


def test_compiled_rows_match_interpreted_numpy(model: RigidBodyModel) -> None:
    rng = np.random.default_rng(11)
    x, u, wind, wake = _random_rows(rng, model, 500)
    compiled = model.derivatives_batch(x, u, wind, wake)
    assert compiled.dtype == np.float64
    _close(compiled, _interpreted(model, x, u, wind, wake))


def test_compiled_complex_rows_match_interpreted_numpy(model: RigidBodyModel) -> None:
    rng = np.random.default_rng(12)
    x, u, wind, wake = _random_rows(rng, model, 300)
    xc = x + 1j * rng.normal(0.0, 1e-3, x.shape)
    uc = u + 1j * rng.normal(0.0, 1e-3, u.shape)
    compiled = model.derivatives_batch(xc, uc, wind, wake)
    assert compiled.dtype == np.complex128
    reference = _interpreted(model, xc, uc, wind.astype(complex), wake.astype(complex))
    _close(compiled.real, reference.real)
    _close(compiled.imag, reference.imag)


def test_point_equals_rows_and_position_does_not_enter(model: RigidBodyModel) -> None:
    rng = np.random.default_rng(13)
    x, u, wind, wake = _random_rows(rng, model, 20)
    rows = model.derivatives_batch(x, u, wind, wake)
    for i in range(len(x)):
        point = model.derivatives(x[i], u[i], wind[i], float(wake[i]))
        np.testing.assert_array_equal(point, rows[i])
        moved = x[i].copy()
        moved[6:9] += 1000.0
        np.testing.assert_array_equal(model.derivatives(moved, u[i], wind[i], float(wake[i])),
                                      point)


def test_compiled_complex_step_matches_interpreted_complex_step(model: RigidBodyModel) -> None:
    """The compiled Jacobian loop against the complex step done by NumPy on the interpreted
    equations (seed rows i h e_j, one vectorised evaluation)."""
    rng = np.random.default_rng(14)
    x, u, wind, wake = _random_rows(rng, model, 5)
    n = N_STATES + N_INPUTS
    seed = np.eye(n) * (1j * COMPLEX_STEP)
    for i in range(len(x)):
        xdot, a, b = model.linearize_many(x[i:i + 1], u[i:i + 1], wind[i], float(wake[i]))
        z = np.concatenate([x[i], u[i]])[None, :] + seed
        f = _interpreted(model, z[:, :N_STATES], z[:, N_STATES:],
                         np.broadcast_to(wind[i].astype(complex), (n, 3)),
                         np.full(n, complex(wake[i])))
        jac = (f.imag / COMPLEX_STEP).T
        _close(xdot[0], f[0].real)
        _close(a[0], jac[:, :N_STATES])
        _close(b[0], jac[:, N_STATES:])
        # Position columns are exactly zero: the equations do not read position.
        assert np.all(a[0][:, 6:9] == 0.0)


def test_complex_step_jacobians_match_central_differences(model: RigidBodyModel) -> None:
    rng = np.random.default_rng(15)
    x, u, wind, _ = _random_rows(rng, model, 3)
    c = airframe_constants(model.aircraft, model.density_kgpm3, model.gravity_mps2)
    xdot, a, b, _, _ = complex_step_jacobians(c, x, u, wind[0], 0.0, COMPLEX_STEP)
    for i in range(len(x)):
        z = np.concatenate([x[i], u[i]])
        for j in range(N_STATES + N_INPUTS):
            h = 1e-6 * max(1.0, abs(z[j]))
            zp, zm = z.copy(), z.copy()
            zp[j] += h
            zm[j] -= h
            fd = (derivatives_point(c, zp[:N_STATES], zp[N_STATES:], wind[0], 0.0)
                  - derivatives_point(c, zm[:N_STATES], zm[N_STATES:], wind[0], 0.0)) / (2 * h)
            col = a[i][:, j] if j < N_STATES else b[i][:, j - N_STATES]
            np.testing.assert_allclose(col, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max() + 1e-9)
        np.testing.assert_array_equal(xdot[i], derivatives_point(c, x[i], u[i], wind[0], 0.0))


def test_non_finite_input_gives_non_finite_rows_not_an_error(model: RigidBodyModel) -> None:
    rng = np.random.default_rng(16)
    x, u, wind, wake = _random_rows(rng, model, 4)
    x[1, 0] = np.nan
    u[2, 3] = np.inf
    out = model.derivatives_batch(x, u, wind, wake)
    assert np.all(np.isfinite(out[[0, 3]]))
    assert not np.all(np.isfinite(out[1]))
    assert not np.all(np.isfinite(out[2]))
    xdot, a, _ = model.linearize_many(x[1:2], u[1:2], wind[0])
    assert not np.all(np.isfinite(a))


def test_rotation_elements_match_the_shared_frames_module() -> None:
    """body_to_ned_many (arrays) and body_to_ned_elements (scalars) against
    refuel_core.frames.dcm_body_to_ned."""
    from refuel_core.frames import dcm_body_to_ned

    rng = np.random.default_rng(18)
    euler = rng.uniform(-1.5, 1.5, size=(20, 3))
    rows = body_to_ned_many(euler)
    for e, r in zip(euler, rows, strict=True):
        reference = dcm_body_to_ned(*e)
        np.testing.assert_allclose(r, reference, atol=1e-15)
        np.testing.assert_allclose(np.array(body_to_ned_elements(*e)).reshape(3, 3), reference,
                                   atol=1e-15)


def test_wrong_shapes_raise_before_the_compiled_loops(model: RigidBodyModel) -> None:
    """The compiled loops do not check bounds: the wrappers reject wrong shapes first."""
    c = airframe_constants(model.aircraft, model.density_kgpm3, model.gravity_mps2)
    x = np.zeros((2, N_STATES))
    x[:, 0] = 120.0
    with pytest.raises(ValueError, match="x must be"):
        derivatives_rows(c, x[:, :12], np.zeros((2, N_INPUTS)), np.zeros((2, 3)), np.zeros(2))
    with pytest.raises(ValueError, match="wind must be"):
        derivatives_rows(c, x, np.zeros((2, N_INPUTS)), np.zeros((1, 3)), np.zeros(2))
    with pytest.raises(ValueError, match="x must be"):
        complex_step_jacobians(c, x, np.zeros((3, N_INPUTS)), np.zeros(3), 0.0, COMPLEX_STEP)
    with pytest.raises(ValueError):
        derivatives_point(c, x[0, :12], np.zeros(N_INPUTS), np.zeros(3), 0.0)


def test_a_control_cycle_compiles_nothing() -> None:
    """Every kernel specialisation the AMPC's cycle uses is prepared at construction: after
    cycles of the closed loop (the first time-varying one included) no kernel gained one. A
    specialisation prepared only at its first call costs milliseconds inside that cycle (a
    strided column once took 8.6 ms). In a fresh interpreter, so that this file's interpreted
    references (which make specialisations of their own) cannot hide one."""
    import json
    import subprocess
    import sys

    script = """
import json
import refuel_sim_node.rigid_body_equations as equations
from refuel_ampc_node.benchmarks import closed_loop_timings
from refuel_ampc_node.params import load_ampc_params
from refuel_sim_node.rigid_body_model import RigidBodyModel
kernels = ("_point_kernel", "_rows_kernel", "_complex_step_kernel", "body_to_ned_elements")
RigidBodyModel()
before = {k: len(getattr(equations, k).signatures) for k in kernels}
closed_loop_timings(5, load_ampc_params())
after = {k: len(getattr(equations, k).signatures) for k in kernels}
print(json.dumps([before, after]))
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True, timeout=240)
    before, after = json.loads(out.stdout.strip().splitlines()[-1])
    assert after == before


def test_compile_kernels_is_idempotent(model: RigidBodyModel) -> None:
    c = airframe_constants(model.aircraft, model.density_kgpm3, model.gravity_mps2)
    compile_kernels(c)
    compile_kernels(c)
    x = np.zeros((1, N_STATES))
    x[0, 0] = 120.0
    assert derivatives_rows(c, x, np.zeros((1, N_INPUTS)), np.zeros((1, 3)),
                            np.zeros(1)).shape == (1, N_STATES)


def test_point_kinematics_and_their_partials(model: RigidBodyModel) -> None:
    """The body point's NED velocity R (V + Omega x r) and offset R r from the compiled loop
    against the DCM of refuel_core.frames, and their partials against central differences."""
    from refuel_core.frames import dcm_body_to_ned

    rng = np.random.default_rng(17)
    x, u, wind, _ = _random_rows(rng, model, 4)
    r_tip = np.array([4.2, 0.6, -0.8])
    lin = model.linearize_many_with_point(x, u, wind[0], 0.0, r_tip)
    plain = model.linearize_many(x, u, wind[0])
    for got, want in zip(lin[:3], plain, strict=True):
        np.testing.assert_array_equal(got, want)

    def point(xi: np.ndarray) -> np.ndarray:
        r = dcm_body_to_ned(*xi[9:12])
        return np.concatenate([r @ (xi[0:3] + np.cross(xi[3:6], r_tip)), r @ r_tip])

    for i in range(len(x)):
        np.testing.assert_allclose(lin.point[i], point(x[i]), rtol=1e-13, atol=1e-12)
        for j in range(N_STATES):
            h = 1e-6 * max(1.0, abs(x[i, j]))
            xp, xm = x[i].copy(), x[i].copy()
            xp[j] += h
            xm[j] -= h
            fd = (point(xp) - point(xm)) / (2 * h)
            np.testing.assert_allclose(lin.d_point[i][:, j], fd, rtol=1e-6, atol=1e-7)
