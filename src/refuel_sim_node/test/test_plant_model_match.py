"""JSBSim and the NumPy model are one model: same numbers, same forces, same motion.

* The committed JSBSim file equals a fresh generation from the parameter source, and holds its
  numbers exactly.
* Mass, inertia and the six body accelerations at perturbed states agree between JSBSim and the
  NumPy model.
* The complex-step Jacobian agrees with central finite differences.
* The same elevator, aileron and rudder doublets flown from trim in both give short-period and
  Dutch-roll frequencies within 10 % (JSBSim's response, identified by a least-squares fit of a
  linear map to its free response, against the eigenvalues of the NumPy Jacobian), and positions
  within 0.1 m over 5 s.
"""

from __future__ import annotations

import math
import time
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import fields
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
from refuel_core.constants import FLIGHT_AIRSPEED_MPS, FLIGHT_ALTITUDE_M, LB_TO_KG
from refuel_core.records import ActuatorCommand
from refuel_sim_node.aircraft_params import RECEIVER
from refuel_sim_node.jsbsim_model import COMMITTED_AIRCRAFT_FILE, generate_aircraft_xml
from refuel_sim_node.jsbsim_plant import JSBSimPlant
from refuel_sim_node.numpy_plant import NumpyPlant
from refuel_sim_node.rigid_body_model import RigidBodyModel, StateIndex, discretize_zoh
from refuel_sim_node.trim import level_state, trim_numpy

FloatArray = npt.NDArray[np.float64]

#: Position agreement over the 5 s doublet responses [m] (measured: about 0.012 m).
POSITION_BOUND_M = 0.1
#: Frequency agreement required by issue 3.
FREQUENCY_TOLERANCE = 0.10
DOUBLET_DURATION_S = 5.0
LONGITUDINAL = [StateIndex.U, StateIndex.W, StateIndex.Q, StateIndex.THETA]
LATERAL = [StateIndex.V, StateIndex.P, StateIndex.R, StateIndex.PHI]


@pytest.fixture(scope="module")
def plant() -> Iterator[JSBSimPlant]:
    with JSBSimPlant() as p:
        yield p


def _trim_point() -> tuple[RigidBodyModel, FloatArray, FloatArray]:
    model = RigidBodyModel()
    t = trim_numpy()
    x = level_state(RECEIVER, t.alpha_rad, t.throttle, FLIGHT_AIRSPEED_MPS, FLIGHT_ALTITUDE_M)
    return model, x, np.array([t.elevator_rad, 0.0, 0.0, t.throttle])


# --- the file ------------------------------------------------------------------------------------
def test_committed_aircraft_file_equals_fresh_generation() -> None:
    assert COMMITTED_AIRCRAFT_FILE.read_text(encoding="utf-8") == generate_aircraft_xml(RECEIVER)


def test_aircraft_file_holds_the_parameter_source_numbers() -> None:
    root = ET.fromstring(generate_aircraft_xml(RECEIVER))
    values = {float(v.text or "nan") for v in root.iter("value")}
    for f in fields(RECEIVER.aero):
        assert getattr(RECEIVER.aero, f.name) in values, f.name
    assert float(root.findtext("mass_balance/emptywt") or "nan") == RECEIVER.mass.mass_kg / LB_TO_KG
    rates = [float(r.text or "nan") for r in root.iter("rate_limit")]
    assert rates == [RECEIVER.actuators.surface_rate_limit_radps] * 3
    lag = float(root.findtext(".//actuator/lag") or "nan")
    assert lag == 1.0 / RECEIVER.propulsion.time_constant_s


def test_jsbsim_mass_and_inertia_equal_the_parameter_source(plant: JSBSimPlant) -> None:
    assert plant.mass_kg() == pytest.approx(RECEIVER.mass.mass_kg, rel=1e-7)
    m = RECEIVER.mass
    expected = np.array(
        [[m.ixx_kgm2, 0.0, -m.ixz_kgm2], [0.0, m.iyy_kgm2, 0.0], [-m.ixz_kgm2, 0.0, m.izz_kgm2]]
    )
    np.testing.assert_allclose(plant.inertia_kgm2(), expected, rtol=1e-7, atol=1e-6)
    np.testing.assert_allclose(RigidBodyModel().inertia_kgm2, expected, rtol=1e-15)


# --- forces and moments --------------------------------------------------------------------------
def test_body_accelerations_agree_at_perturbed_states(plant: JSBSimPlant) -> None:
    rng = np.random.default_rng(20240603)
    model = RigidBodyModel(density_kgpm3=plant.density_kgpm3(), gravity_mps2=plant.gravity_mps2())
    t = plant.trim
    for _ in range(6):
        x = level_state(RECEIVER, t.alpha_rad, t.throttle, FLIGHT_AIRSPEED_MPS, FLIGHT_ALTITUDE_M)
        x[0:3] += rng.normal(0.0, [3.0, 4.0, 3.0])
        x[3:6] += rng.normal(0.0, 0.15, 3)
        x[9:12] += rng.normal(0.0, [0.3, 0.05, 0.5])
        u = np.array([
            t.elevator_rad + rng.normal(0.0, 0.05), rng.normal(0.0, 0.1), rng.normal(0.0, 0.1),
            t.throttle,
        ])
        wind = rng.normal(0.0, 3.0, 3)
        acc_jsbsim = plant.accelerations_at(x, u, wind)
        acc_numpy = model.derivatives(x, u, wind)[0:6]
        np.testing.assert_allclose(acc_jsbsim, acc_numpy, rtol=1e-5, atol=1e-6)
        # Big enough to test something: a perturbed state is far from equilibrium.
        assert np.max(np.abs(acc_numpy[0:3])) > 0.1


def test_plant_is_back_at_its_initial_condition_after_the_diagnostic(plant: JSBSimPlant) -> None:
    before = plant.reset()
    model, x, u = _trim_point()
    plant.accelerations_at(x + 1.0, u)
    after = plant.state
    # JSBSim's initial-condition object keeps rounding residue of its previous use, so the
    # restored state agrees to the last bits only, not bit for bit.
    np.testing.assert_allclose(after.pos_ned_m, before.pos_ned_m, rtol=1e-14, atol=1e-9)
    np.testing.assert_allclose(after.vel_body_mps, before.vel_body_mps, rtol=1e-13, atol=1e-12)
    np.testing.assert_array_equal(after.euler_rad, before.euler_rad)
    assert after.t_s == before.t_s


# --- the Jacobian --------------------------------------------------------------------------------
def test_jacobian_matches_central_finite_differences() -> None:
    model, x, u = _trim_point()
    rng = np.random.default_rng(7)
    x = x + rng.normal(0.0, [2, 2, 2, 0.05, 0.05, 0.05, 0, 0, 0, 0.2, 0.05, 0.3, 50.0])
    wind = np.array([2.0, -3.0, 1.0])
    a, b = model.jacobians(x, u, wind, wake_p_radps=0.02)
    z0 = np.concatenate([x, u])
    jac_fd = np.empty((13, 17))
    for k in range(17):
        h = 1e-6 * max(1.0, abs(z0[k]))
        zp, zm = z0.copy(), z0.copy()
        zp[k] += h
        zm[k] -= h
        fp = model.derivatives(zp[:13], zp[13:], wind, 0.02)
        fm = model.derivatives(zm[:13], zm[13:], wind, 0.02)
        jac_fd[:, k] = (fp - fm) / (2.0 * h)
    np.testing.assert_allclose(a, jac_fd[:, :13], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(b, jac_fd[:, 13:], rtol=1e-5, atol=1e-6)
    # The longitudinal and lateral couplings that matter are present and signed as expected.
    assert a[StateIndex.Q, StateIndex.W] < 0.0  # M_alpha: static stability
    assert a[StateIndex.R, StateIndex.V] > 0.0  # N_beta: weathercock stability
    assert b[StateIndex.Q, 0] < 0.0 and b[StateIndex.P, 1] < 0.0 and b[StateIndex.R, 2] < 0.0


def test_jacobian_is_fast_enough_to_linearise_every_cycle() -> None:
    model, x, u = _trim_point()
    model.jacobians(x, u)
    times = []
    for _ in range(30):
        t0 = time.perf_counter()
        model.jacobians(x, u)
        times.append(time.perf_counter() - t0)
    # Measured about 0.17 ms; the bound only catches a gross regression on a loaded machine.
    assert float(np.median(times)) < 3e-3


# --- doublets ------------------------------------------------------------------------------------
def _doublet(t_s: float, amplitude: float, start_s: float = 0.5, half_s: float = 0.5) -> float:
    if start_s <= t_s < start_s + half_s:
        return amplitude
    if start_s + half_s <= t_s < start_s + 2.0 * half_s:
        return -amplitude
    return 0.0


def _fly_doublet(
    plant: JSBSimPlant | NumpyPlant, amplitudes: tuple[float, float, float]
) -> FloatArray:
    """States (n + 1, 13) every control period from trim through the doublet and after it."""
    plant.reset()
    t = plant.trim
    period = plant.params.control_period_s
    states = [plant.model_state()]
    for k in range(round(DOUBLET_DURATION_S / period)):
        tk = k * period
        plant.step(ActuatorCommand(
            t.elevator_rad + _doublet(tk, amplitudes[0]), _doublet(tk, amplitudes[1]),
            _doublet(tk, amplitudes[2]), t.throttle,
        ))
        states.append(plant.model_state())
    return np.array(states)


def _identified_modes(states: FloatArray, columns: list[StateIndex], dt_s: float) -> list[complex]:
    """Continuous eigenvalues of the linear map that best fits the free response (after 1.5 s).

    Least squares X[k+1] = Phi X[k] on the deviations from trim, lambda = log(eig(Phi)) / dt:
    the discrete-time fit of a linear system's free response (dynamic mode decomposition).
    """
    start = round(1.5 / dt_s)
    y = states[start:, columns] - states[0, columns]
    phi = y[1:].T @ np.linalg.pinv(y[:-1].T)
    return [complex(np.log(complex(z)) / dt_s) for z in np.linalg.eigvals(phi)]


def _fastest_oscillation(eigenvalues: list[complex] | npt.NDArray[Any]) -> complex:
    osc = [complex(e) for e in eigenvalues if complex(e).imag > 1e-6]
    return max(osc, key=abs)


def _jacobian_mode(block: list[StateIndex]) -> complex:
    model, x, u = _trim_point()
    a, _ = model.jacobians(x, u)
    return _fastest_oscillation(np.linalg.eigvals(a[np.ix_(block, block)]))


@pytest.fixture(scope="module")
def doublets(plant: JSBSimPlant) -> dict[str, tuple[FloatArray, FloatArray]]:
    twin = NumpyPlant()
    out = {}
    for name, amps in (
        ("elevator", (math.radians(1.0), 0.0, 0.0)),
        ("aileron", (0.0, math.radians(3.0), 0.0)),
        ("rudder", (0.0, 0.0, math.radians(3.0))),
    ):
        out[name] = (_fly_doublet(plant, amps), _fly_doublet(twin, amps))
    return out


@pytest.mark.parametrize("surface", ["elevator", "aileron", "rudder"])
def test_doublet_positions_agree_over_5_s(
    doublets: dict[str, tuple[FloatArray, FloatArray]], surface: str
) -> None:
    xj, xn = doublets[surface]
    err = np.abs(xj[:, 6:9] - xn[:, 6:9]).max()
    assert err < POSITION_BOUND_M
    # The doublet moved the aircraft measurably off its trim path (so the bound means something).
    straight = xj[0, 6:9] + np.outer(np.arange(len(xj)) * 0.02, [FLIGHT_AIRSPEED_MPS, 0, 0])
    assert np.abs(xj[:, 6:9] - straight).max() > 10 * POSITION_BOUND_M
    # Attitudes agree to a small fraction of the response.
    response = np.abs(xj[:, 9:11] - xj[0, 9:11]).max()
    assert np.abs(xj[:, 9:11] - xn[:, 9:11]).max() < 0.05 * response


def test_short_period_frequency_matches(doublets: dict[str, tuple[FloatArray, FloatArray]]) -> None:
    xj, xn = doublets["elevator"]
    sp_jsbsim = _fastest_oscillation(_identified_modes(xj, LONGITUDINAL, 0.02))
    sp_numpy_fit = _fastest_oscillation(_identified_modes(xn, LONGITUDINAL, 0.02))
    sp_model = _jacobian_mode(LONGITUDINAL)
    assert 2.0 < abs(sp_model) < 6.0  # a short period of a few rad/s, as for a business jet
    assert abs(sp_jsbsim) == pytest.approx(abs(sp_model), rel=FREQUENCY_TOLERANCE)
    assert abs(sp_jsbsim) == pytest.approx(abs(sp_numpy_fit), rel=0.03)
    zeta_model = -sp_model.real / abs(sp_model)
    assert -sp_jsbsim.real / abs(sp_jsbsim) == pytest.approx(zeta_model, abs=0.05)


@pytest.mark.parametrize("surface", ["aileron", "rudder"])
def test_dutch_roll_frequency_matches(
    doublets: dict[str, tuple[FloatArray, FloatArray]], surface: str
) -> None:
    xj, xn = doublets[surface]
    dr_jsbsim = _fastest_oscillation(_identified_modes(xj, LATERAL, 0.02))
    dr_numpy_fit = _fastest_oscillation(_identified_modes(xn, LATERAL, 0.02))
    dr_model = _jacobian_mode(LATERAL)
    assert 1.0 < abs(dr_model) < 4.0
    assert abs(dr_jsbsim) == pytest.approx(abs(dr_model), rel=FREQUENCY_TOLERANCE)
    assert abs(dr_jsbsim) == pytest.approx(abs(dr_numpy_fit), rel=0.03)
    zeta_model = -dr_model.real / abs(dr_model)
    assert -dr_jsbsim.real / abs(dr_jsbsim) == pytest.approx(zeta_model, abs=0.02)


def test_zoh_discretisation_matches_integrating_the_linear_model() -> None:
    model, x, u = _trim_point()
    a, b = model.jacobians(x, u)
    dt = 0.02
    ad, bd = discretize_zoh(a, b, dt)
    rng = np.random.default_rng(5)
    dx = rng.normal(0.0, 0.1, 13)
    du = rng.normal(0.0, 0.02, 4)
    # Reference: the linear ODE d(dx)/dt = A dx + B du integrated with 2000 RK4 substeps.
    h = dt / 2000
    y = dx.copy()
    for _ in range(2000):
        k1 = a @ y + b @ du
        k2 = a @ (y + 0.5 * h * k1) + b @ du
        k3 = a @ (y + 0.5 * h * k2) + b @ du
        k4 = a @ (y + h * k3) + b @ du
        y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(ad @ dx + bd @ du, y, rtol=1e-9, atol=1e-12)


def test_state_vector_of_a_plant_record_round_trips(plant: JSBSimPlant) -> None:
    t = plant.trim
    s = plant.reset()
    for _ in range(30):
        s = plant.step(ActuatorCommand(t.elevator_rad + 0.02, 0.03, 0.0, 0.5))
    x = RigidBodyModel().state_from_record(s)
    np.testing.assert_array_equal(x, plant.model_state())
    assert x[StateIndex.THRUST] == pytest.approx(plant.thrust_n)
    air = RigidBodyModel().air_data(x, s.wind_ned_mps)
    assert air.airspeed_mps == pytest.approx(s.airspeed_mps, rel=1e-12)
    assert air.alpha_rad == pytest.approx(s.alpha_rad, abs=1e-12)
    assert air.beta_rad == pytest.approx(s.beta_rad, abs=1e-12)
    np.testing.assert_allclose(RigidBodyModel().probe_tip_ned_m(x), s.probe_tip_ned_m, atol=1e-9)
