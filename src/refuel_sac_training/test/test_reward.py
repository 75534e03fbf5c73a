"""Reward of the SAC rendezvous against the formula of paper §3.2 (plus the stated additions)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from refuel_sac_node.geometry import Outcome
from refuel_sac_training.reward import reward_terms, shaping_potential

from refuel_sac_node.config import RewardParams

PARAMS = RewardParams(
    c1_per_m=0.03,
    c2=0.7,
    c3_per_rad=4.0,
    c4=0.2,
    r_safe=-80.0,
    gate_bonus=25.0,
    progress_per_m=0.5,
    progress_cross_weight=2.0,
    shaping_gamma=0.95,
)


def test_each_term_matches_the_formula() -> None:
    rel = np.array([-30.0, 4.0, -12.0])
    prev_rel = np.array([-31.0, 4.5, -12.5])
    a, a_prev = np.array([0.2, -0.5, 0.9]), np.array([0.1, 0.3, 0.9])
    t = reward_terms(rel, prev_rel, 0.15, a, a_prev, Outcome.RUNNING, PARAMS)
    dist = math.sqrt(30.0**2 + 4.0**2 + 12.0**2)
    assert t.distance == pytest.approx(-0.03 * dist)
    assert t.heading == pytest.approx(0.7 * math.exp(-4.0 * 0.15))
    assert t.smoothness == pytest.approx(-0.2 * math.sqrt(0.1**2 + 0.8**2))
    assert t.safety == 0.0 and t.gate == 0.0
    phi = -0.5 * math.sqrt(30.0**2 + (2 * 4.0) ** 2 + (2 * 12.0) ** 2)
    phi_prev = -0.5 * math.sqrt(31.0**2 + (2 * 4.5) ** 2 + (2 * 12.5) ** 2)
    assert t.progress == pytest.approx(0.95 * phi - phi_prev)
    assert t.total == pytest.approx(t.distance + t.heading + t.smoothness + t.progress)


def test_heading_term_is_symmetric_and_peaks_at_zero() -> None:
    z = np.zeros(3)
    vals = [reward_terms(z, z, h, z, z, Outcome.RUNNING, PARAMS).heading for h in (-0.3, 0.0, 0.3)]
    assert vals[0] == pytest.approx(vals[2])
    assert vals[1] == pytest.approx(0.7)
    assert vals[1] > vals[0]


@pytest.mark.parametrize(
    "outcome",
    [
        Outcome.VORTEX_CORE,
        Outcome.HOSE,
        Outcome.TANKER_BODY,
        Outcome.CORRIDOR_EXIT,
        Outcome.GATE_MISS,
    ],
)
def test_safety_failures_pay_r_safe_once(outcome: Outcome) -> None:
    z = np.zeros(3)
    t = reward_terms(z, z, 0.0, z, z, outcome, PARAMS)
    assert t.safety == -80.0 and t.gate == 0.0


def test_gate_pays_the_bonus_and_timeout_nothing() -> None:
    z = np.zeros(3)
    assert reward_terms(z, z, 0.0, z, z, Outcome.GATE, PARAMS).gate == 25.0
    t = reward_terms(z, z, 0.0, z, z, Outcome.TIMEOUT, PARAMS)
    assert t.gate == 0.0 and t.safety == 0.0


def test_paper_form_when_additions_are_off() -> None:
    p = RewardParams(gate_bonus=0.0, progress_per_m=0.0)
    rel, prev = np.array([-20.0, 1.0, -3.0]), np.array([-25.0, 1.0, -3.0])
    t = reward_terms(rel, prev, 0.05, np.ones(3), np.zeros(3), Outcome.GATE, p)
    expected = (
        -p.c1_per_m * np.linalg.norm(rel)
        + p.c2 * math.exp(-p.c3_per_rad * 0.05)
        - p.c4 * math.sqrt(3.0)
    )
    assert t.total == pytest.approx(expected)


def test_closing_in_earns_positive_progress() -> None:
    far, near = np.array([-40.0, 2.0, -8.0]), np.array([-39.0, 2.0, -8.0])
    assert shaping_potential(near, PARAMS) > shaping_potential(far, PARAMS)
    p = RewardParams(shaping_gamma=1.0, progress_cross_weight=3.0)
    t = reward_terms(near, far, 0.0, np.zeros(3), np.zeros(3), Outcome.RUNNING, p)
    weighted = [math.sqrt(v[0] ** 2 + (3 * v[1]) ** 2 + (3 * v[2]) ** 2) for v in (far, near)]
    assert t.progress == pytest.approx(p.progress_per_m * (weighted[0] - weighted[1]))
    assert t.progress > 0.0
