"""The environment's compiled tick (env_kernels) against its interpreted definition.

``RendezvousEnv(reference=True)`` ticks with ``GuidanceTracker.step``, the ``geometry`` checks
and the interpreted surrogate drogue; the default ticks with their compiled twins. Both are
computed here, from the same seeds and actions: whole episodes (to the gate and out of the
corridor, on the full hose and on the surrogate), each check on states spread over every verdict,
the tracker on saturating commands and the surrogate off the default track.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from collections.abc import Callable

import numpy as np
import pytest
from refuel_core.frames import dcm_body_to_ned, tanker_to_ned
from refuel_core.records import AircraftState, DrogueState
from refuel_core.tanker import TankerTrack
from refuel_core.wind.dryden import DrydenParams, DrydenTurbulence
from refuel_sac_node.geometry import Outcome, envelope_check
from refuel_sac_node.guidance_tracker import GuidanceCommand, GuidanceTracker, TrackerParams
from refuel_sac_training.drogue_models import DrogueModelKind, SurrogateDrogue
from refuel_sac_training.env import RendezvousEnv
from refuel_sac_training.env_kernels import CompiledTracker
from refuel_sac_training.reference_guidance import ReferenceGuidance
from refuel_sim_node.aircraft_params import RECEIVER

from refuel_sac_node.config import EnvParams

#: Largest difference allowed between the two paths (the brief of issue 19: 1e-9).
TOL = 1e-9


def _fly_both(
    kind: DrogueModelKind,
    seed: int,
    policy: Callable[[RendezvousEnv, np.random.Generator], np.ndarray],
    tanker: TankerTrack | None = None,
) -> tuple[str, int]:
    """Fly one episode on both paths with the same actions (chosen on the reference env);
    compare every observation, reward, flag, info and record; (outcome, decisions)."""
    ref = RendezvousEnv(drogue_kind=kind, tanker=tanker, reference=True)
    fast = RendezvousEnv(drogue_kind=kind, tanker=tanker)
    try:
        obs_r, info_r = ref.reset(seed=seed)
        obs_f, info_f = fast.reset(seed=seed)
        np.testing.assert_array_equal(obs_r, obs_f)
        assert info_r == info_f
        rng = np.random.default_rng(seed)
        n = 0
        while True:
            action = policy(ref, rng)
            obs_r, rew_r, term_r, trunc_r, info_r = ref.step(action)
            obs_f, rew_f, term_f, trunc_f, info_f = fast.step(action)
            n += 1
            np.testing.assert_allclose(obs_f, obs_r, rtol=0.0, atol=TOL)
            assert rew_f == pytest.approx(rew_r, rel=0.0, abs=TOL)
            assert (term_f, trunc_f) == (term_r, trunc_r)
            assert info_f["outcome"] == info_r["outcome"]
            assert info_f["saturated_ticks"] == info_r["saturated_ticks"]
            assert info_f["t_s"] == info_r["t_s"]
            assert list(info_f["reward_terms"]) == list(info_r["reward_terms"])
            for key, value in info_r["reward_terms"].items():
                assert info_f["reward_terms"][key] == pytest.approx(value, rel=0.0, abs=TOL)
            for a, b in (
                (fast.receiver_state.pos_ned_m, ref.receiver_state.pos_ned_m),
                (fast.receiver_state.vel_body_mps, ref.receiver_state.vel_body_mps),
                (fast.receiver_state.surfaces_rad, ref.receiver_state.surfaces_rad),
                (fast.drogue_state.hose_points_ned_m, ref.drogue_state.hose_points_ned_m),
                (fast.drogue_state.vel_ned_mps, ref.drogue_state.vel_ned_mps),
                (fast.target_state.pos_ned_m, ref.target_state.pos_ned_m),
            ):
                np.testing.assert_allclose(a, b, rtol=0.0, atol=TOL)
            if term_r or trunc_r:
                return str(info_r["outcome"]), n
    finally:
        ref.close()
        fast.close()


def _law() -> Callable[[RendezvousEnv, np.random.Generator], np.ndarray]:
    p = EnvParams()
    law = ReferenceGuidance(p.action.as_tuple(), 1.0 / p.decision_rate_hz)
    law.reset()
    return lambda env, _rng: law.action(env.raw_state())


def _random(env: RendezvousEnv, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(-1.0, 1.0, 3)


@pytest.mark.parametrize("kind", [DrogueModelKind.HOSE, DrogueModelKind.SURROGATE])
def test_an_episode_to_the_gate_is_the_reference_episode(kind: DrogueModelKind) -> None:
    outcome, n = _fly_both(kind, 10_000, _law())
    assert outcome == "gate" and n > 50


@pytest.mark.parametrize("kind", [DrogueModelKind.HOSE, DrogueModelKind.SURROGATE])
def test_random_actions_give_the_reference_episode(kind: DrogueModelKind) -> None:
    outcome, _ = _fly_both(kind, 21, _random)
    assert outcome != "gate"


def test_off_the_north_track_the_paths_agree() -> None:
    """A tanker on track 0.7 rad: the frame maps round, the episodes still agree to TOL."""
    outcome, _ = _fly_both(DrogueModelKind.SURROGATE, 10_001, _law(), TankerTrack(track_rad=0.7))
    assert outcome == "gate"


# ---------------------------------------------------------------------------- tick outcome
def _receiver(cg: np.ndarray, vel: np.ndarray, euler: np.ndarray, t_s: float) -> AircraftState:
    probe = cg + dcm_body_to_ned(*euler) @ np.asarray(RECEIVER.geometry.probe_tip_body_m)
    return AircraftState(
        t_s=t_s,
        pos_ned_m=cg,
        vel_ned_mps=vel,
        vel_body_mps=np.array([120.0, 0.0, 3.0]),
        euler_rad=euler,
        rates_body_radps=np.zeros(3),
        airspeed_mps=120.0,
        alpha_rad=0.03,
        beta_rad=0.0,
        surfaces_rad=np.zeros(3),
        throttle=0.3,
        wind_ned_mps=np.zeros(3),
        probe_tip_ned_m=probe,
    )


def _states(env: RendezvousEnv, rng: np.random.Generator, n: int) -> list[AircraftState]:
    """Receiver states spread over the tanker's body, its wake, the hose, the gate region and
    outside the corridor."""
    tanker, drogue = env.tanker, env.drogue_state
    t = float(drogue.t_s)
    track = tanker.track_rad
    out = []
    for k in range(n):
        region = k % 4
        euler = np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.1, 0.2),
                          track + rng.uniform(-0.4, 0.4)])
        rel_vel = rng.uniform(-2.0, 4.0, 3)
        if region == 0:  # anywhere from far behind to above the tanker
            offset = rng.uniform([-120.0, -40.0, -40.0], [30.0, 40.0, 10.0])
            cg = tanker.point_ned_m(offset, t)
        elif region == 1:  # around the hose and the drogue
            i = rng.integers(0, drogue.hose_points_ned_m.shape[0])
            cg = drogue.hose_points_ned_m[i] + rng.normal(0.0, 3.0, 3)
        else:  # the probe near the drogue: gate, gate miss, running
            rel = tanker_to_ned(rng.uniform([-13.0, -3.0, -3.0], [2.0, 3.0, 3.0]), track)
            euler[2] = track + rng.uniform(-0.15, 0.15)
            probe_body = np.asarray(RECEIVER.geometry.probe_tip_body_m)
            cg = drogue.pos_ned_m + rel - dcm_body_to_ned(*euler) @ probe_body
            rel_vel = tanker_to_ned(rng.uniform([-0.5, -1.0, -1.0], [4.0, 1.0, 1.0]), track)
        out.append(_receiver(cg, drogue.vel_ned_mps + rel_vel, euler, t))
    return out


def _compare_verdicts(env: RendezvousEnv, receivers: list[AircraftState]) -> set[Outcome]:
    seen = set()
    drogue = env.drogue_state
    for receiver in receivers:
        env._receiver = receiver
        env.reference = True
        want = env._tick_outcome()
        env.reference = False
        got = env._tick_outcome()
        assert got is want, (receiver, want, got)
        seen.add(want)
        if want is not Outcome.NUMERICAL:
            check = envelope_check(receiver.pos_ned_m, receiver.t_s, drogue, env.tanker,
                                   env.wake, env.params.envelope)
            np.testing.assert_allclose(
                env._clearances,
                [check.vortex_clearance_m, check.tanker_clearance_m, check.hose_clearance_m],
                rtol=0.0, atol=TOL,
            )
    return seen


@pytest.mark.parametrize("track_rad", [0.0, 0.7])
def test_every_verdict_of_the_compiled_checks_is_the_reference_verdict(track_rad: float) -> None:
    with RendezvousEnv(tanker=TankerTrack(track_rad=track_rad)) as env:
        env.reset(seed=4)
        rng = np.random.default_rng(17)
        seen = _compare_verdicts(env, _states(env, rng, 4000))
        # A record with one non-finite number, and a drogue without hose points.
        good = env.receiver_state
        for name in ("pos_ned_m", "rates_body_radps", "wind_ned_mps", "probe_tip_ned_m"):
            bad = getattr(good, name).copy()
            bad[1] = math.nan
            seen |= _compare_verdicts(env, [dataclasses.replace(good, **{name: bad})])
        seen |= _compare_verdicts(env, [dataclasses.replace(good, alpha_rad=math.inf)])
        env._drogue_state = dataclasses.replace(env.drogue_state, vel_ned_mps=np.full(3, np.nan))
        seen |= _compare_verdicts(env, [good])
        env._drogue_state = DrogueState(t_s=good.t_s, pos_ned_m=good.pos_ned_m + [0.5, 0, 0],
                                        vel_ned_mps=good.vel_ned_mps)
        seen |= _compare_verdicts(env, [good])
    assert seen == set(Outcome) - {Outcome.TIMEOUT}, seen


def test_without_a_wake_the_vortex_check_is_off() -> None:
    p = EnvParams()
    p = dataclasses.replace(p, wind=dataclasses.replace(p.wind, wake_enabled=False))
    with RendezvousEnv(p) as env:
        env.reset(seed=2)
        assert env.wake is None
        _compare_verdicts(env, _states(env, np.random.default_rng(5), 400))
        assert env._clearances[0] == math.inf


# ---------------------------------------------------------------------------- tracker
def test_the_compiled_tracker_is_the_tracker_to_the_bit() -> None:
    rng = np.random.default_rng(9)
    params = TrackerParams()
    for track in (0.0, 0.7):
        tracker = GuidanceTracker(params, 0.02, RECEIVER)
        compiled = CompiledTracker(tracker)
        base = _receiver(np.zeros(3), np.array([120.0, 0.0, 0.0]), np.zeros(3), 0.0)
        start = dataclasses.replace(base, surfaces_rad=np.array([0.01, -0.02, 0.003]),
                                    throttle=0.4)
        tracker.reset(start, track)
        compiled.reset(start, track)
        assert compiled.references == tracker.references
        saturated = 0
        for k in range(3000):
            # Large commands and wild states drive every limit and anti-windup branch; calm
            # stretches between them let the demands settle inside the limits.
            cmd = GuidanceCommand(*rng.uniform([-0.3, -0.3, -6.0], [0.3, 0.3, 6.0]))
            state = start if k % 100 >= 40 else dataclasses.replace(
                base,
                euler_rad=rng.uniform([-1.2, -0.4, -3.0], [1.2, 0.4, 3.0]),
                rates_body_radps=rng.uniform(-1.0, 1.0, 3),
                airspeed_mps=float(rng.uniform(0.0, 160.0)),
                beta_rad=float(rng.uniform(-0.2, 0.2)),
                vel_ned_mps=rng.uniform([80.0, -20.0, -10.0], [150.0, 20.0, 10.0]),
            )
            if k % 100 >= 40:
                cmd = GuidanceCommand(0.0, 0.0, 0.0)
            want = tracker.step(cmd, state)
            got, sat = compiled.step(cmd.psi_dot_radps, cmd.theta_dot_radps, cmd.accel_mps2,
                                     state)
            assert got == want.command and sat == want.saturated
            assert compiled.references == tracker.references
            saturated += sat
        assert 0 < saturated < 3000


# ---------------------------------------------------------------------------- surrogate
@pytest.mark.parametrize("track_rad", [0.0, 0.7])
def test_the_compiled_surrogate_is_the_surrogate(track_rad: float) -> None:
    tanker = TankerTrack(track_rad=track_rad)
    turbulence = DrydenTurbulence(DrydenParams(seed=3), tanker)
    offsets = np.column_stack([-np.linspace(0.0, 24.0, 21), np.zeros(21),
                               -np.linspace(0.0, 7.0, 21) ** 1.2])
    pair = [SurrogateDrogue(offsets, tanker, turbulence, compiled=c) for c in (False, True)]
    receiver = _receiver(np.zeros(3), np.array([120.0, 0.0, 0.0]), np.zeros(3), 0.0)
    states = [s.reset(0.0) for s in pair]
    for k in range(1, 400):
        t = 0.02 * k if k % 50 else 0.02 * (k - 1)  # now and then a repeated time (no step)
        states = [s.advance(t, receiver) for s in pair]
        want, got = states
        assert got.t_s == want.t_s
        for a, b in ((got.pos_ned_m, want.pos_ned_m), (got.vel_ned_mps, want.vel_ned_mps),
                     (got.hose_points_ned_m, want.hose_points_ned_m)):
            if track_rad == 0.0:
                np.testing.assert_array_equal(a, b)
            else:
                np.testing.assert_allclose(a, b, rtol=0.0, atol=TOL)
    calm = [SurrogateDrogue(offsets, tanker, None, compiled=c) for c in (False, True)]
    for s in calm:
        s.reset(0.0)
    np.testing.assert_array_equal(calm[1].advance(0.5, receiver).hose_points_ned_m,
                                  calm[0].advance(0.5, receiver).hose_points_ned_m)


# ---------------------------------------------------------------------------- math threads
def test_one_blas_thread_changes_no_number_and_is_restored(monkeypatch: pytest.MonkeyPatch) -> None:
    """reset/step run with one BLAS thread (env.one_math_thread): the same episode as with the
    libraries' own thread counts, which are back as they were after each call."""
    from threadpoolctl import ThreadpoolController

    from refuel_sac_training import env as env_module

    def blas_threads() -> list[int]:
        libraries = ThreadpoolController().select(user_api="blas").info()
        return [int(i["num_threads"]) for i in libraries]

    def episode() -> list[np.ndarray]:
        with RendezvousEnv() as env:
            out = [env.reset(seed=10_000)[0]]
            for k in range(40):
                out.append(env.step(np.array([0.3, -0.2, 0.1]) * math.sin(k))[0])
            return out

    before = blas_threads()
    limited = episode()
    assert blas_threads() == before
    monkeypatch.setattr(env_module, "one_math_thread", contextlib.nullcontext)
    free = episode()
    for a, b in zip(limited, free, strict=True):
        np.testing.assert_array_equal(a, b)
