"""The shipped policy loads with the NumPy forward pass alone and flies the controller."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from refuel_core.params import ParameterError
from refuel_core.records import Controller
from refuel_sac_node.geometry import ACTION_DIM, OBS_DIM
from refuel_sac_node.node import SacNodeParams, load_policy
from refuel_sac_node.policy import (
    SHIPPED_POLICY_PATH,
    PolicyStatus,
    SacPolicy,
    SacRendezvousController,
)

from refuel_sac_node.config import ENV_VERSION, EnvParams


def test_shipped_policy_matches_the_environment() -> None:
    policy = load_policy("")
    assert policy.metadata["env_version"] == ENV_VERSION
    assert policy.obs_scales.tolist() == list(EnvParams().observation.as_tuple())
    assert float(policy.metadata["target_filter_time_constant_s"]) == (
        SacNodeParams().target_filter_time_constant_s
    )
    ctrl = SacRendezvousController(policy, SacNodeParams())
    assert isinstance(ctrl, Controller) and ctrl.name == "sac"


def test_forward_pass_is_tanh_of_the_relu_stack() -> None:
    policy = SacPolicy.load(SHIPPED_POLICY_PATH)
    obs = np.random.default_rng(0).uniform(-2.0, 2.0, size=OBS_DIM)
    h = obs
    for w, b in policy.layers:
        h = np.maximum(w @ h + b, 0.0)
    expected = np.tanh(policy.mu[0] @ h + policy.mu[1])
    result = policy.act(obs)
    assert result.status is PolicyStatus.OK and result.action.shape == (ACTION_DIM,)
    np.testing.assert_allclose(result.action, expected, atol=1e-12)
    bad = policy.act(np.full(OBS_DIM, np.nan))
    assert bad.status is PolicyStatus.INVALID_INPUT and np.all(bad.action == 0.0)


def test_save_and_load_round_trip(tmp_path: Path) -> None:
    policy = SacPolicy.load(SHIPPED_POLICY_PATH)
    copy = SacPolicy.load(policy.save(tmp_path / "copy.npz"))
    obs = np.linspace(-1.0, 1.0, OBS_DIM)
    np.testing.assert_array_equal(copy.forward(obs), policy.forward(obs))


def test_missing_policy_file_names_the_parameter(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="policy_path"):
        load_policy(str(tmp_path / "absent.npz"))
    with pytest.raises(ValueError, match="cannot load"):
        SacPolicy.load(tmp_path / "absent.npz")
