"""Parameters of the adaptive MPC (YAML ``ampc_node: ros__parameters:``, config/ampc_node.yaml).

Limits, trim and the probe tip are *not* parameters here: they come from the receiver's one
parameter source (:mod:`refuel_sim_node.aircraft_params`) and its trim, so the controller can
never disagree with the plant about them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from refuel_core.constants import (
    CLOSURE_SPEED_MAX_MPS,
    CLOSURE_SPEED_MIN_MPS,
    HANDOVER_RANGE_M,
    MODE_SWITCH_HYSTERESIS_M,
    MPC_CONTROL_HORIZON,
    MPC_PREDICTION_HORIZON,
)
from refuel_core.params import ParameterError, load_params, param
from refuel_core.scenario import ScenarioParams

from refuel_ampc_node.linear_model import Discretisation

#: Node name used in the YAML file.
NODE_NAME = "ampc_node"

#: Default closure speed [m/s]: 0.8 m/s, inside the DESIGN §5 window 0.5..1.5 m/s with 0.3 m/s
#: of margin below it and 0.7 m/s above, because the drogue's own fore-aft motion in the paper
#: scenario (about 0.3-0.4 m/s RMS relative to the tanker) adds to the closure seen at the
#: capture plane, mostly upwards when the receiver has fallen behind its plan; 1.0 m/s gave more
#: "closure too fast" outcomes in the tuning runs (experiments/ampc/README.md).
DEFAULT_CLOSURE_SPEED_MPS = 0.8

#: Iteration cap of the QP: Clarabel converges in 8-14 iterations on these problems (benchmark
#: loop and the paper scenario), so 50 is only reached by a problem that would not converge.
DEFAULT_SOLVER_MAX_ITERATIONS = 50
#: Wall-clock safety net of one solve [s]: ten MPC periods, far above the measured p99 of
#: 0.4-0.7 ms even on this loaded 2-core machine, so it never decides a run's outcome.
DEFAULT_SOLVER_TIME_LIMIT_S = 1.0

#: Increment-AR(7) drogue model per tanker axis, identified by ``python -m
#: experiments.ampc.identify_drogue --first-seed 1000 --seeds 8 --order 7`` (paper scenario,
#: MPC period 0.1 s; held-out seeds 1008-1015: RMS 0.26 m lateral / 0.49 m vertical at 1 s).
INCREMENT_AR_X = (2.96013, -3.77119, 2.83608, -1.53301, 0.68742, -0.23528, 0.02727)
INCREMENT_AR_Y = (2.72621, -2.78266, 1.41404, -0.52916, 0.18115, 0.03404, -0.05571)
INCREMENT_AR_Z = (3.03823, -3.84568, 2.79081, -1.48570, 0.67864, -0.22649, 0.03002)
#: Largest spectral radius accepted for an increment-AR model: its increments must decay.
MAX_AR_SPECTRAL_RADIUS = 1.0


@dataclass(frozen=True)
class AmpcParams:
    """Adaptive MPC settings. Weights are per output / per input (diagonal Q and R)."""

    dt_s: float = param(0.1, "control period = prediction step [s]", low=0.005, high=0.5)
    np_steps: int = param(MPC_PREDICTION_HORIZON, "prediction horizon Np [steps] (paper Table 1)",
                          low=1, high=200)
    nc_steps: int = param(MPC_CONTROL_HORIZON, "control horizon Nc [steps] (paper Table 1)",
                          low=1, high=50)
    observer_lambda: float = param(0.9, "incremental observer pole lambda (paper §4.1)",
                                   low=0.0, high=0.999)
    observer_enabled: bool = param(
        True, "estimate and compensate the disturbance with the incremental observer (paper "
        "§4.1); false: d_hat stays 0 (the ablation without the observer)")
    q_position: tuple[float, ...] = param(
        [4.0, 4.0, 4.0], "Q on probe-tip position error X, Y, Z [1/m^2]", low=0.0)
    q_velocity: tuple[float, ...] = param(
        [0.5, 0.5, 0.5], "Q on probe-tip velocity error X, Y, Z [s^2/m^2]", low=0.0)
    q_body: tuple[float, ...] = param(
        [0.0, 0.05, 0.0, 10.0, 1.0, 10.0, 300.0, 50.0, 0.0, 0.0],
        "Q on the body error states du, dv, dw [s^2/m^2], dp, dq, dr [s^2/rad^2], dphi, dtheta, "
        "dpsi [1/rad^2], dthrust [-] (extra outputs with reference 0; see prediction_model)",
        low=0.0)
    r_increment: tuple[float, ...] = param(
        [50.0, 15.0, 50.0, 5.0],
        "R on increments of elevator, aileron, rudder [1/rad^2] and throttle [-]", low=1e-9)
    bank_feedforward: bool = param(
        False, "reference of the bank output: the coordinated-turn bank atan(-a_left / g) of the "
        "predicted drogue's lateral acceleration instead of level (README \"Bank feedforward\")")
    bank_feedforward_limit_rad: float = param(
        0.5236, "bound on the feedforward bank reference [rad] (30 deg)", low=0.0, high=1.0)
    sideslip_reference: bool = param(
        False, "reference of the dv output: the measured wind's body-y component (zero sideslip), "
        "so that its weight penalises sideslip rather than inertial lateral velocity in gusts")
    relinearise: bool = param(
        True, "linearise at the current state every cycle (paper §4.1); false: keep the trim "
        "model in calm air (an LTI MPC, for diagnostics: experiments.ampc.tracking_probe)")
    ltv_points: int = param(
        0, "extra linearisation points along the horizon (0: the paper's one model per cycle); "
        "the previous plan, rolled out on this cycle's model, gives the states (README "
        "\"Successive linearisation\")", low=0, high=100)
    terminal_cost: bool = param(
        False, "add the increment-LQ cost-to-go of the trim model as terminal weight on the "
        "horizon's last state (README \"Terminal weight\"); false: the paper's cost")
    solver: str = param("clarabel", "QP solver: clarabel (persistent) or a qpsolvers name")
    solver_max_iterations: int = param(
        DEFAULT_SOLVER_MAX_ITERATIONS, "interior-point iteration cap of the QP (the primary, "
        "deterministic limit: a run gives the same commands on a loaded machine)",
        low=1, high=1000)
    solver_time_limit_s: float = param(
        DEFAULT_SOLVER_TIME_LIMIT_S, "wall-clock safety net of one QP solve [s]; a later answer "
        "is a failure (fallback). Generous so that it does not decide outcomes; cycles slower "
        "than dt_s are counted separately (AmpcDiagnostics.deadline_misses)",
        low=1e-5, high=10.0)
    closure_speed_mps: float = param(DEFAULT_CLOSURE_SPEED_MPS, "planned closure speed [m/s]",
                                     low=CLOSURE_SPEED_MIN_MPS, high=CLOSURE_SPEED_MAX_MPS)
    closure_accel_mps2: float = param(0.5, "closure-profile ramp acceleration [m/s^2]",
                                      low=0.01, high=5.0)
    closure_gate_window_m: tuple[float, ...] = param(
        [6.0, 3.2], "distances behind the drogue between which the closure waits for alignment "
        "[m] (start, end; equal values switch the gate off)", low=0.0, high=20.0)
    closure_gate_radius_m: float = param(
        0.5, "radial error above which the closure holds inside the gate window [m]",
        low=0.01, high=10.0)
    drogue_measured: bool = param(
        False, "the drogue input is a measurement (the scenario's sensing is not the truth): "
        "its position goes through the complementary filter; set from the scenario by the "
        "launch and the runners (scenario_parameters)")
    drogue_filter_gain: float = param(
        0.02, "complementary-filter gain alpha per tick on a measured drogue position "
        "(refuel_ampc_node.drogue_filter; 1: the measurement as it comes)", low=1e-3, high=1.0)
    wave_off_range_m: float = param(
        0.0, "within this distance behind the drogue a radial error above wave_off_radius_m "
        "turns the closure plan back [m] (0: no wave-off)", low=0.0, high=10.0)
    wave_off_radius_m: float = param(0.35, "radial error that starts a wave-off [m]",
                                     low=0.01, high=10.0)
    wave_off_back_to_m: float = param(
        3.2, "distance behind the drogue a wave-off backs off to [m] (> wave_off_range_m)",
        low=0.01, high=20.0)
    wave_off_speed_mps: float = param(0.5, "back-off speed of a wave-off [m/s]", low=0.01,
                                      high=CLOSURE_SPEED_MAX_MPS)
    wave_off_accel_mps2: float = param(2.0, "the wave-off plan's turn-back acceleration "
                                       "[m/s^2]", low=0.01, high=20.0)
    wave_off_lookahead_s: float = param(
        0.0, "the wave-off judges the radial error this far ahead at most, at its growth rate "
        "over the last cycle [s] (0: the error now; refuel_ampc_node.reference.WaveOff)",
        low=0.0, high=10.0)
    reference_error_limit_m: tuple[float, ...] = param(
        [2.0, 1.0, 1.0],
        "largest position error X, Y, Z the reference may ask the MPC to remove [m] "
        "(reference governor; keeps large errors from demanding steep banks)", low=0.01)
    drogue_predictor: str = param(
        "increment_ar", "drogue predictor: increment_ar (fixed, identified offline), wind_arx "
        "(direct multi-step ARX on the drogue and the receiver's measured wind, "
        "refuel_ampc_node.wind_predictor), ar (online AR-RLS), velocity "
        "(refuel_ampc_node.reference) or hold (no prediction: the drogue stays where it is "
        "seen over the whole horizon, the paper's y_ref with no drogue model)",
        choices=["increment_ar", "wind_arx", "ar", "velocity", "hold"])
    drogue_wind_arx_file: str = param(
        "", "wind_arx coefficients (.npz in refuel_ampc_node.wind_predictor's format, as "
        "experiments.ampc.identify_wind_arx writes it); empty: the packaged ones (paper "
        "scenario, tuning seeds 1100-1139)")
    drogue_increment_ar_x: tuple[float, ...] = param(
        list(INCREMENT_AR_X), "increment-AR coefficients b_1..b_p of the drogue's tanker X "
        "(experiments.ampc.identify_drogue; paper scenario, tuning seeds 1000-1007)")
    drogue_increment_ar_y: tuple[float, ...] = param(
        list(INCREMENT_AR_Y), "increment-AR coefficients b_1..b_p of the drogue's tanker Y")
    drogue_increment_ar_z: tuple[float, ...] = param(
        list(INCREMENT_AR_Z), "increment-AR coefficients b_1..b_p of the drogue's tanker Z")
    drogue_ar_order: int = param(4, "order p of the AR drogue predictor", low=1, high=20)
    drogue_ar_forgetting: float = param(0.99, "RLS forgetting factor of the AR predictor",
                                        low=0.5, high=1.0)
    drogue_max_excursion_m: float = param(
        5.0, "largest believable predicted drogue displacement over the horizon [m]",
        low=0.1, high=100.0)
    drogue_filter_tau_s: float = param(0.3, "drogue velocity low-pass time constant [s]",
                                       low=0.001, high=10.0)
    drogue_decay_s: float = param(1.0, "decay of the extrapolated drogue velocity [s]",
                                  low=0.01, high=1e6)
    discretisation: Discretisation = param(Discretisation.ZOH,
                                           "euler (paper §4.1) or zoh (matrix exponential)")
    throttle_rate_limit_per_s: float = param(2.0, "throttle rate limit [1/s]", low=1e-3,
                                             high=100.0)
    use_measured_wind: bool = param(True, "linearise at the measured wind at the CG")
    affine_model: bool = param(
        True, "add the linearisation offset as a known term (false: the paper's form)")
    tanker_track_rad: float = param(0.0, "tanker ground track, clockwise from north [rad]",
                                    low=-math.pi, high=math.pi)
    handover_range_m: float = param(
        HANDOVER_RANGE_M, "probe-drogue range of the handover to docking [m] (paper §5: 10 m)",
        low=0.5)
    restart_arm_range_m: float = param(
        HANDOVER_RANGE_M + MODE_SWITCH_HYSTERESIS_M,
        "beyond this range the controller re-arms: the next entry into handover_range_m restarts "
        "it (observer, plan, closure profile) from that state [m]; the mode switch's handover "
        "range plus its hysteresis, so a run that starts at the handover point never restarts",
        low=0.5)

    def __post_init__(self) -> None:
        if self.ltv_points >= self.np_steps:
            raise ParameterError("ltv_points", f"must be below np_steps={self.np_steps}")
        if self.ltv_points > 0 and self.terminal_cost:
            raise ParameterError("ltv_points", "the time-varying prediction has no terminal "
                                 "weight: set terminal_cost false")
        if self.restart_arm_range_m < self.handover_range_m:
            raise ParameterError("restart_arm_range_m", "must be >= handover_range_m")
        for name, size in (("q_position", 3), ("q_velocity", 3), ("q_body", 10),
                           ("r_increment", 4), ("reference_error_limit_m", 3)):
            value = getattr(self, name)
            if len(value) != size:
                raise ParameterError(name, f"needs {size} elements, got {len(value)}")
            if not all(math.isfinite(v) and v >= 0.0 for v in value):
                raise ParameterError(name, "elements must be finite and >= 0")
        if len(self.closure_gate_window_m) != 2 or (
                self.closure_gate_window_m[0] < self.closure_gate_window_m[1]):
            raise ParameterError("closure_gate_window_m", "needs [start, end] with start >= end")
        if self.wave_off_range_m > 0.0 and self.wave_off_back_to_m <= self.wave_off_range_m:
            raise ParameterError("wave_off_back_to_m", "must exceed wave_off_range_m")
        if not all(v > 0.0 for v in self.r_increment):
            raise ParameterError("r_increment", "elements must be > 0 (P positive definite)")
        if self.nc_steps > self.np_steps:
            raise ParameterError("nc_steps", f"must not exceed np_steps={self.np_steps}")
        orders = set()
        for name in ("drogue_increment_ar_x", "drogue_increment_ar_y", "drogue_increment_ar_z"):
            coeffs = getattr(self, name)
            if len(coeffs) < 1 or not all(math.isfinite(v) for v in coeffs):
                raise ParameterError(name, "needs at least one finite coefficient")
            if _spectral_radius(coeffs) >= MAX_AR_SPECTRAL_RADIUS:
                raise ParameterError(name, "the AR model of the increments is unstable "
                                           f"(spectral radius >= {MAX_AR_SPECTRAL_RADIUS})")
            orders.add(len(coeffs))
        if len(orders) != 1:
            raise ParameterError("drogue_increment_ar_x", "the three axes need the same order")
        if not self.solver:
            raise ParameterError("solver", "must name a solver")

    @property
    def regularised_states(self) -> tuple[int, ...]:
        """Indices (into the 10 body error states) that carry a weight in ``q_body``."""
        return tuple(i for i, w in enumerate(self.q_body) if w > 0.0)

    @property
    def q_diag(self) -> tuple[float, ...]:
        """Output weights in output order [X, Y, Z, Xdot, Ydot, Zdot, weighted body states]."""
        return (tuple(self.q_position) + tuple(self.q_velocity)
                + tuple(self.q_body[i] for i in self.regularised_states))


def _spectral_radius(coeffs: tuple[float, ...]) -> float:
    """Largest |root| of z^p - b_1 z^(p-1) - ... - b_p (the AR model's poles)."""
    roots = np.roots(np.concatenate([[1.0], -np.asarray(coeffs, dtype=float)]))
    return float(np.max(np.abs(roots))) if len(roots) else 0.0


def default_params_file() -> Path:
    """The package's config/ampc_node.yaml (source tree or installed share)."""
    here = Path(__file__).resolve().parent.parent / "config" / "ampc_node.yaml"
    if here.is_file():
        return here
    return Path(str(resources.files("refuel_ampc_node"))).parent / "config" / "ampc_node.yaml"


def load_ampc_params(
    params_file: str | Path | None = None, overrides: tuple[str, ...] = ()
) -> AmpcParams:
    """AmpcParams from the YAML (default: the package's) and ``name:=value`` overrides."""
    path = default_params_file() if params_file is None else Path(params_file)
    return load_params(AmpcParams, NODE_NAME, params_file=path, overrides=overrides)


def scenario_parameters(scenario: ScenarioParams) -> tuple[tuple[str, Any], ...]:
    """The parameters a scenario sets on the AMPC, as (name, value) pairs: the tanker's track
    and whether the drogue it sees is a measurement (refuel_core.sensing)."""
    return (("tanker_track_rad", scenario.tanker_track_rad),
            ("drogue_measured", not scenario.sensing.is_truth))


def scenario_overrides(scenario: ScenarioParams) -> list[str]:
    """:func:`scenario_parameters` as ``name:=value`` overrides."""
    return [f"{name}:={str(value).lower() if isinstance(value, bool) else value}"
            for name, value in scenario_parameters(scenario)]
