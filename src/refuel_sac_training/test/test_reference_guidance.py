"""The reference guidance law flies the rendezvous environment to the docking gate."""

from __future__ import annotations

import numpy as np
import pytest
from refuel_sac_training.env import RendezvousEnv
from refuel_sac_training.reference_guidance import ReferenceGuidance, ReferenceGuidanceGains

#: Training-range seeds (never validation or evaluation seeds) on which the law is flown.
SEEDS = (10_000, 10_001, 10_002)


def test_reference_law_reaches_the_gate_in_the_paper_scenario() -> None:
    """Closed loop in the full paper scenario (wake + sigma_w = 3 m/s): every seed ends at the
    aligned gate. The law is not perfect (environment v5: 99 of 100 demonstration episodes,
    119 of 120 tuning-check episodes on the full hose), so this is a check of the loop signs
    and gains on three seeds, not a success-rate claim."""
    with RendezvousEnv() as env:
        law = ReferenceGuidance(env.params.action.as_tuple(), 1.0 / env.params.decision_rate_hz)
        for seed in SEEDS:
            env.reset(seed=seed)
            law.reset()
            done = False
            info: dict[str, object] = {}
            while not done:
                a = law.action(env.raw_state())
                assert a.shape == (3,) and np.all(np.abs(a) <= 1.0)
                _, _, terminated, truncated, info = env.step(a)
                done = terminated or truncated
            assert info["outcome"] == "gate", (seed, info["outcome"])


def test_signs_point_towards_the_drogue() -> None:
    """Probe left of and below the drogue, slow: turn right, pitch up, accelerate."""
    law = ReferenceGuidance((0.05, 0.05, 1.5), 0.2)
    state = np.array([-40.0, 3.0, -5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    a = law.action(state)
    assert a[0] > 0.0 and a[1] > 0.0 and a[2] > 0.0


def test_bad_construction_is_refused() -> None:
    with pytest.raises(ValueError, match="action_scales"):
        ReferenceGuidance((0.05, -1.0, 1.5), 0.2)
    with pytest.raises(ValueError, match="decision_dt_s"):
        ReferenceGuidance((0.05, 0.05, 1.5), 0.0)
    with pytest.raises(ValueError, match="lateral_gain_per_s"):
        ReferenceGuidanceGains(lateral_gain_per_s=float("nan"))
