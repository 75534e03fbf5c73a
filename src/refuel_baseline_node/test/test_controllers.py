"""The baselines behind the controller interface, built by the node's ``build_controller``."""

from __future__ import annotations

from refuel_baseline_node.fuzzy_pid import FuzzyPidController, FuzzyPidParams
from refuel_baseline_node.ndi import NdiController, NdiParams
from refuel_baseline_node.node import BaselineNodeParams, build_controller
from refuel_baseline_node.pid import PidController, PidParams
from refuel_core.records import Controller

from refuel_baseline_node.config import BaselineKind, load_baseline_params


def test_every_baseline_is_a_controller() -> None:
    for ctrl in (PidController(PidParams()), FuzzyPidController(FuzzyPidParams()),
                 NdiController(NdiParams())):
        assert isinstance(ctrl, Controller)
    assert {PidController(PidParams()).name, FuzzyPidController(FuzzyPidParams()).name,
            NdiController(NdiParams()).name} == {"pid", "fuzzy_pid", "ndi"}


def test_build_controller_follows_the_choice() -> None:
    params = load_baseline_params()
    assert isinstance(params, BaselineNodeParams)
    assert params.controller is BaselineKind.PID
    for kind, cls in ((BaselineKind.PID, PidController),
                      (BaselineKind.FUZZY_PID, FuzzyPidController),
                      (BaselineKind.NDI, NdiController)):
        ctrl = build_controller(params, kind)
        assert isinstance(ctrl, cls) and ctrl.name == kind.value
    assert isinstance(build_controller(params), PidController)
