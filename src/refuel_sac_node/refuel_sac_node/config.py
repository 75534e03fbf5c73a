"""Parameters of the SAC rendezvous: environment geometry, reward, observation/action scales.

Every number the environment, the reward and the inference controller use is a field here, with
its unit and the reason for its value; the YAML file ``config/sac_node.yaml`` (ROS 2 layout
``sac_node: ros__parameters:``) overrides them, loaded by :func:`load_sac_params`.

Frames: relative positions are the probe tip minus the drogue in the tanker frame (X forward
along the tanker's track, Y left, Z up; :func:`refuel_core.frames.ned_to_tanker`), so a receiver
behind and below the drogue has dx < 0 and dz < 0 (paper §3.1, §5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path

from refuel_core.constants import (
    DEG_TO_RAD,
    HANDOVER_RANGE_M,
    RENDEZVOUS_START_RANGE_M,
    TANKER_SPAN_M,
    WAKE_CORE_RADIUS_M,
)
from refuel_core.params import ParameterError, load_params, param
from refuel_core.wind.field import WindFieldParams

from refuel_sac_node.guidance_tracker import TrackerParams

#: Node name of the YAML section (``sac_node: ros__parameters:``).
NODE_NAME = "sac_node"

#: Environment version, written next to a shipped policy: bump it whenever the observation,
#: the action mapping, the dynamics or the termination rules change meaning.
ENV_VERSION = "rendezvous-v5"

#: Half span of the receiver [m]: the 2.5 t receiver is a Learjet 24 scaled by (m/m_ref)^(1/3)
#: (refuel_sim_node.aircraft_params): 34.0 ft * 0.751 = 7.8 m span. Used as the clearance that
#: the envelopes add around the receiver's CG (a wing tip can touch what the CG does not).
RECEIVER_HALF_SPAN_M = 3.9

#: Default clearance margin on top of the receiver's half span [m] (design choice: one probe
#: length of safety, small against the corridor width).
ENVELOPE_MARGIN_M = 0.6


def _check_finite_fields(obj: object) -> None:
    for f in fields(obj):  # type: ignore[arg-type]
        value = getattr(obj, f.name)
        if isinstance(value, float) and not math.isfinite(value):
            raise ParameterError(f.name, f"must be finite, got {value!r}")


@dataclass(frozen=True)
class StartParams:
    """Where an episode starts: the observation area behind and below the drogue (paper §5)."""

    behind_m: float = param(
        RENDEZVOUS_START_RANGE_M,
        "nominal start, probe behind the drogue along -X [m] (paper §5)",
        low=15.0,
        high=200.0,
    )
    below_m: float = param(
        10.0,
        "nominal start, probe below the drogue along -Z [m] (design choice: one receiver "
        "span plus the hose's sag, under the downwash core region)",
        low=0.0,
        high=40.0,
    )
    jitter_x_m: float = param(5.0, "uniform start jitter along X, +/- [m]", low=0.0, high=20.0)
    jitter_y_m: float = param(5.0, "uniform start jitter along Y, +/- [m]", low=0.0, high=10.0)
    jitter_z_m: float = param(3.0, "uniform start jitter along Z, +/- [m]", low=0.0, high=10.0)
    jitter_speed_mps: float = param(
        1.0,
        "uniform jitter of the start ground speed relative to the tanker, +/- [m/s]",
        low=0.0,
        high=5.0,
    )
    jitter_heading_rad: float = param(
        0.5 * DEG_TO_RAD,
        "uniform jitter of the start heading about the tanker track, +/- [rad]",
        low=0.0,
        high=0.3,
    )
    formation: bool = param(
        True,
        "start holding station: ground velocity along the (jittered) heading at the (jittered) "
        "speed, turned into the local relative wind (InitialCondition.formation, as the "
        "mission's start); false: trimmed in the local air, drifting with the gust it starts in",
    )

    def __post_init__(self) -> None:
        _check_finite_fields(self)
        if not isinstance(self.formation, bool):
            raise ParameterError("formation", "expected true/false")
        if self.behind_m - self.jitter_x_m <= HANDOVER_RANGE_M:
            raise ParameterError(
                "behind_m", "start (minus jitter) must lie outside the docking gate"
            )


@dataclass(frozen=True)
class GateParams:
    """The docking gate: where SAC hands over to the AMPC (paper §4: within 10 m of the drogue).

    Success needs all of: probe-drogue range <= ``range_m``, |dy| <= ``lateral_tol_m``,
    |dz| <= ``vertical_tol_m``, |psi - track| <= ``heading_tol_rad`` and a closure speed du
    within [``closure_min_mps``, ``closure_max_mps``] (so the AMPC receives a closing receiver
    that it can slow to the 0.5-1.5 m/s contact window, DESIGN §5). Inside ``range_m`` a
    receiver that is not aligned yet may still align (the gate is reached the first tick all
    tolerances hold); it misses when it comes within ``overrun_range_m`` unaligned or passes the
    drogue's plane.
    """

    range_m: float = param(
        HANDOVER_RANGE_M, "gate range, probe tip to drogue [m] (paper §4)", low=1.0
    )
    lateral_tol_m: float = param(
        2.0,
        "lateral alignment tolerance at the gate [m] (design choice: the AMPC's 20-step horizon "
        "removes 2 m at 10 m range well inside its constraints)",
        low=0.1,
    )
    vertical_tol_m: float = param(2.0, "vertical alignment tolerance at the gate [m]", low=0.1)
    heading_tol_rad: float = param(
        10.0 * DEG_TO_RAD, "heading tolerance about the tanker track at the gate [rad]", low=0.001
    )
    closure_min_mps: float = param(
        0.0, "slowest closure speed at the gate [m/s] (must still be closing)", low=-5.0, high=10.0
    )
    closure_max_mps: float = param(
        5.0,
        "fastest closure speed at the gate [m/s] (design choice: 2 s of AMPC braking at "
        "0.7 m/s^2 idle-thrust deceleration reach the 1.5 m/s contact window)",
        low=0.1,
        high=20.0,
    )

    overrun_range_m: float = param(
        4.0,
        "inside this probe-drogue range a receiver not yet aligned has overrun the gate: a miss "
        "(R_safe). Design choice: 4 m is the receiver's probe length (4.8 m from the CG), so the "
        "nose reaches the basket and hose region",
        low=0.5,
    )

    def __post_init__(self) -> None:
        _check_finite_fields(self)
        if self.closure_min_mps >= self.closure_max_mps:
            raise ParameterError("closure_min_mps", "must be below closure_max_mps")
        if self.overrun_range_m >= self.range_m:
            raise ParameterError("overrun_range_m", "must be below range_m")


@dataclass(frozen=True)
class CorridorParams:
    """The approach corridor (tanker frame, probe relative to the drogue); leaving it ends the
    episode with R_safe (paper §3.2). The top is kept below the vortex cores' height band."""

    behind_max_m: float = param(100.0, "farthest allowed distance behind the drogue [m]", low=20.0)
    ahead_max_m: float = param(
        0.0,
        "probe may not pass the drogue's plane by more than this [m] (past it = a miss)",
        low=0.0,
        high=5.0,
    )
    half_width_m: float = param(
        15.0,
        "lateral half width [m] (design choice: inside the 15.7 m half spacing of the cores)",
        low=2.0,
    )
    below_max_m: float = param(35.0, "deepest allowed position below the drogue [m]", low=5.0)
    above_max_m: float = param(
        5.0, "highest allowed position above the drogue [m] (the hose runs up and forward)", low=0.5
    )

    def __post_init__(self) -> None:
        _check_finite_fields(self)


@dataclass(frozen=True)
class EnvelopeParams:
    """The collision envelope: tanker body, the hose, the wake vortex cores (paper §3.2).

    The receiver's CG is checked against each part inflated by the receiver's half span plus a
    margin (``RECEIVER_HALF_SPAN_M`` + ``ENVELOPE_MARGIN_M``), at every tracker tick.
    Tanker geometry (a 40 m span tanker, DESIGN §3; assumed KC-10-like proportions, not survey
    data): a fuselage cylinder along X and a wing slab, in the tanker frame about its reference
    point (the wing's aerodynamic centre).
    """

    vortex_radius_m: float = param(
        WAKE_CORE_RADIUS_M + RECEIVER_HALF_SPAN_M + ENVELOPE_MARGIN_M,
        "keep-out radius about each vortex core axis, for the CG [m]: core radius rc (1.5 m, paper "
        "Table 1, where V_theta peaks) + receiver half span + margin",
        low=0.5,
    )
    hose_clearance_m: float = param(
        RECEIVER_HALF_SPAN_M + ENVELOPE_MARGIN_M,
        "keep-out distance of the CG from any hose point or link [m]",
        low=0.1,
    )
    fuselage_fwd_m: float = param(25.0, "tanker nose ahead of its reference point [m]")
    fuselage_aft_m: float = param(30.0, "tanker tail behind its reference point [m]", low=0.0)
    fuselage_radius_m: float = param(
        3.0 + RECEIVER_HALF_SPAN_M + ENVELOPE_MARGIN_M,
        "tanker fuselage radius (3 m) inflated by the receiver clearance [m]",
        low=0.1,
    )
    wing_half_span_m: float = param(
        0.5 * TANKER_SPAN_M, "tanker wing half span [m] (DESIGN §3)", low=1.0
    )
    wing_chord_m: float = param(8.0, "tanker wing chord about the reference point [m]", low=0.5)
    wing_thickness_m: float = param(
        1.5 + 2.0 * (RECEIVER_HALF_SPAN_M + ENVELOPE_MARGIN_M),
        "tanker wing slab thickness (1.5 m) inflated by the receiver clearance on both sides [m]",
        low=0.1,
    )

    def __post_init__(self) -> None:
        _check_finite_fields(self)


@dataclass(frozen=True)
class ObservationScales:
    """Divisors that bring the state [dx, dy, dz, du, dv, dw, phi, theta, psi] to order one.

    Each scale is the size of that quantity over a typical episode (start offsets of 50 m behind
    and 10 m below, relative speeds of a few m/s, bank up to 30°); ``clip`` bounds the scaled
    values so that a far-off state cannot saturate the networks' inputs.
    """

    position_x_m: float = param(50.0, "scale of dx [m] (start range, paper §5)", low=1e-3)
    position_y_m: float = param(10.0, "scale of dy [m]", low=1e-3)
    position_z_m: float = param(10.0, "scale of dz [m] (start depth)", low=1e-3)
    velocity_mps: float = param(5.0, "scale of du, dv, dw [m/s]", low=1e-3)
    bank_rad: float = param(30.0 * DEG_TO_RAD, "scale of phi [rad]", low=1e-3)
    pitch_rad: float = param(10.0 * DEG_TO_RAD, "scale of theta [rad]", low=1e-3)
    heading_rad: float = param(10.0 * DEG_TO_RAD, "scale of psi - tanker track [rad]", low=1e-3)
    clip: float = param(5.0, "scaled values are clipped to +/- clip", low=1.0)

    def __post_init__(self) -> None:
        _check_finite_fields(self)

    def as_tuple(self) -> tuple[float, ...]:
        """The nine divisors in state order."""
        v = self.velocity_mps
        return (
            self.position_x_m,
            self.position_y_m,
            self.position_z_m,
            v,
            v,
            v,
            self.bank_rad,
            self.pitch_rad,
            self.heading_rad,
        )


@dataclass(frozen=True)
class ActionScales:
    """Physical action = normalised action in [-1, 1]^3 times these (paper §3.1:
    A = [psi_dot_cmd, theta_dot_cmd, a_cmd])."""

    psi_dot_max_radps: float = param(
        0.05,
        "largest turn-rate command [rad/s]: a coordinated turn at 120 m/s with "
        "tan(phi) = V psi_dot / g gives 31° of bank",
        low=1e-3,
        high=0.3,
    )
    theta_dot_max_radps: float = param(
        0.05,
        "largest pitch-rate command [rad/s] (2.9°/s; the short period is ~3.4 rad/s)",
        low=1e-3,
        high=0.3,
    )
    accel_max_mps2: float = param(
        1.5,
        "largest along-track acceleration command [m/s^2] (8000 N on 2500 kg gives 3.2 "
        "minus drag; idle thrust decelerates by ~0.7)",
        low=0.05,
        high=5.0,
    )

    def __post_init__(self) -> None:
        _check_finite_fields(self)

    def as_tuple(self) -> tuple[float, float, float]:
        """Scales in action order [rad/s, rad/s, m/s^2]."""
        return (self.psi_dot_max_radps, self.theta_dot_max_radps, self.accel_max_mps2)


@dataclass(frozen=True)
class RewardParams:
    """Composite reward (paper §3.2), per decision step:

    R = -c1 ||P_uav - P_drogue|| + c2 exp(-c3 |dpsi|) - c4 ||A_t - A_{t-1}|| + R_safe
        (+ R_gate + F_progress).

    ``A`` is the normalised action in [-1, 1]^3. Two additions of ours, not in the paper, both
    stated here and switchable off (set to 0 for the paper's form):

    * ``gate_bonus``: a terminal reward on reaching the docking gate, so that success is worth
      more than lingering near the drogue;
    * ``progress_per_m``: potential-based shaping F = gamma_s Phi(s') - Phi(s) with
      Phi = -progress_per_m * sqrt(dx^2 + (w dy)^2 + (w dz)^2), w = ``progress_cross_weight``
      (Ng, Harada & Russell, ICML 1999: with gamma_s equal to the learner's discount such a term
      leaves the optimal policy unchanged; we use gamma_s = 1, see ``shaping_gamma``). It
      turns the slow -c1 distance signal (0.01 per metre per 0.2 s step) into a per-step
      reward for closing, weighted towards lateral/vertical alignment, which the 10 m gate's
      +/-2 m tolerance needs. It was added because training budgets of ~2000 episodes (paper
      §5.2) within an hour of CPU need a denser signal.

    R_safe (-100) exceeds the distance penalty of lingering for the whole time-out
    (225 steps x 0.01 x 50 m = 112 at most near the start), so leaving the corridor early is
    never better than staying in it.
    """

    c1_per_m: float = param(
        0.01, "distance weight c1 [1/m]: -0.5 per step at the 50 m start", low=0.0
    )
    c2: float = param(0.1, "heading-alignment weight c2 [-]", low=0.0)
    c3_per_rad: float = param(10.0, "heading-alignment sharpness c3 [1/rad]", low=0.0)
    c4: float = param(0.1, "action-smoothness weight c4 [-]", low=0.0)
    r_safe: float = param(
        -100.0, "R_safe on breaching the collision envelope or leaving the corridor [-]", high=0.0
    )
    gate_bonus: float = param(
        50.0, "terminal reward on reaching the gate [-] (our addition)", low=0.0
    )
    progress_per_m: float = param(
        1.0,
        "potential-based progress shaping weight [1/m] (our addition; 0 = paper's form)",
        low=0.0,
    )
    progress_cross_weight: float = param(
        3.0, "weight w of dy, dz in the shaping potential's distance [-]", low=0.0
    )
    shaping_gamma: float = param(
        1.0,
        "discount in the shaping term F = gamma Phi(s') - Phi(s) [-]. 1 (undiscounted): with "
        "Phi < 0 and gamma < 1 the term pays (1 - gamma)|Phi| per step for standing still, more "
        "the farther away, which rewarded hovering far from the drogue in our first runs",
        low=0.0,
        high=1.0,
    )

    def __post_init__(self) -> None:
        _check_finite_fields(self)


@dataclass(frozen=True)
class EnvParams:
    """The whole rendezvous environment (YAML: ``sac_node: ros__parameters:``)."""

    decision_rate_hz: float = param(
        5.0,
        "SAC decision rate [Hz]: the policy acts every 1/5 s, the tracker runs in between",
        low=0.5,
        high=50.0,
    )
    tracker_rate_hz: float = param(
        50.0,
        "guidance tracker / plant control rate [Hz] (the graph's lockstep period)",
        low=10.0,
        high=500.0,
    )
    time_limit_s: float = param(45.0, "episode time-out [s]", low=1.0)
    target_filter_time_constant_s: float = param(
        1.5,
        "time constant of the low-passed drogue the policy observes [s] "
        "(refuel_sac_node.target_filter; 0 = the instantaneous drogue, as in v4). Design "
        "choice: the velocity's corner (0.11 Hz) is half the hose's first lateral mode "
        "(0.22 Hz), and 1.5 s is short against the 20-40 s rendezvous",
        low=0.0,
        high=20.0,
    )
    start: StartParams = param(StartParams(), "start area")
    gate: GateParams = param(GateParams(), "docking gate")
    corridor: CorridorParams = param(CorridorParams(), "approach corridor")
    envelope: EnvelopeParams = param(EnvelopeParams(), "collision envelope")
    observation: ObservationScales = param(ObservationScales(), "observation scales")
    action: ActionScales = param(ActionScales(), "action scales")
    reward: RewardParams = param(RewardParams(), "reward constants")
    tracker: TrackerParams = param(TrackerParams(), "guidance tracker loop bandwidths and limits")
    wind: WindFieldParams = param(
        WindFieldParams(), "wind field (wake + Dryden); seed set per episode"
    )

    def __post_init__(self) -> None:
        _check_finite_fields(self)
        ratio = self.tracker_rate_hz / self.decision_rate_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ParameterError(
                "decision_rate_hz",
                "tracker_rate_hz must be an integer multiple of decision_rate_hz",
            )

    @property
    def ticks_per_decision(self) -> int:
        """Tracker ticks per policy decision."""
        return int(round(self.tracker_rate_hz / self.decision_rate_hz))

    @property
    def tracker_dt_s(self) -> float:
        """Tracker period [s]."""
        return 1.0 / self.tracker_rate_hz

    @property
    def max_decisions(self) -> int:
        """Decisions before the time-out."""
        return int(math.ceil(self.time_limit_s * self.decision_rate_hz))


def default_params_file() -> Path:
    """The package's ``config/sac_node.yaml`` (source layout)."""
    return Path(__file__).resolve().parent.parent / "config" / "sac_node.yaml"


def load_sac_params(
    params_file: str | Path | None = None, overrides: tuple[str, ...] | list[str] = ()
) -> EnvParams:
    """Load :class:`EnvParams` from YAML (``sac_node: ros__parameters:``) and ``name:=value``."""
    return load_params(EnvParams, NODE_NAME, params_file=params_file, overrides=list(overrides))
