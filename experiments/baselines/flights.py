"""Docking controllers with explicit parameters, flown by the product's one campaign runner.

:func:`refuel_evaluation.campaign.run_campaign` flies controllers *by name*, built by the
registry :func:`refuel_mission.registry.make_controller` from their package YAML for each run's
scenario. The studies here also fly parameter sets that are in no package YAML (tuning
candidates, ``--params-file`` overlays). A :class:`ControllerSpec` names a controller (``pid``,
``fuzzy_pid``, ``ndi`` or ``ampc``) and carries either ``None`` (the registry's controller,
exactly what the node flies) or its frozen parameter dataclass (it pickles across processes;
every run builds a fresh controller from it). Parameters that a scenario sets on a controller
(the AMPC's tanker track and whether its drogue is a measurement,
:func:`refuel_ampc_node.params.scenario_parameters`) are applied per run, as the registry does,
so scenario overrides such as ``sensing.preset:=modest`` reach every controller.

Every run is :func:`refuel_evaluation.campaign.run_one` (registry controllers) or the same
:func:`refuel_mission.inprocess.run_mission` + :func:`refuel_evaluation.metrics.compute_metrics`
with the spec's controller; :func:`fly_campaign` spreads them over
:func:`refuel_evaluation.campaign.map_with_progress` and returns them in seed order, so the
figures do not depend on the number of workers.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.params import AmpcParams, load_ampc_params, scenario_parameters
from refuel_baseline_node.drogue_estimate import DrogueEstimate
from refuel_baseline_node.node import build_controller
from refuel_core.records import Controller
from refuel_core.scenario import MissionPhase, ScenarioParams
from refuel_evaluation.campaign import RunResult, map_with_progress, run_one
from refuel_evaluation.metrics import compute_metrics
from refuel_mission.inprocess import run_mission
from refuel_mission.registry import (
    CONTROLLER_NAMES,
    RENDEZVOUS_NAME,
    ampc_drogue_estimate,
    make_controller,
)

from refuel_baseline_node.config import BaselineKind, BaselineNodeParams


@dataclass(frozen=True)
class ControllerSpec:
    """A docking controller by name; ``params`` is its parameter dataclass (``PidParams``,
    ``FuzzyPidParams``, ``NdiParams`` or ``AmpcParams``), or None for the registry's."""

    name: str
    params: Any = None
    #: A baseline on the AMPC's drogue estimate predicted this far ahead [s]
    #: (``drogue_estimate: filtered_predicted``); None: the drogue as measured.
    drogue_lead_s: float | None = None

    def __post_init__(self) -> None:
        if self.name not in CONTROLLER_NAMES:
            raise ValueError(f"unknown controller {self.name!r}; choose from {CONTROLLER_NAMES}")
        if self.drogue_lead_s is not None and (self.name == "ampc" or self.params is None):
            raise ValueError("drogue_lead_s needs a baseline with explicit params")


def default_params(name: str) -> Any:
    """The start parameters of controller ``name``: a baseline's code defaults, the AMPC's
    package YAML (before any scenario parameters)."""
    if name == "ampc":
        return load_ampc_params()
    if name not in CONTROLLER_NAMES:
        raise ValueError(f"unknown controller {name!r}; choose from {CONTROLLER_NAMES}")
    return getattr(BaselineNodeParams(), name)


def for_scenario(params: AmpcParams, scenario: ScenarioParams) -> AmpcParams:
    """The AMPC's parameters with what ``scenario`` sets on them (as ampc_node gets them)."""
    return dataclasses.replace(params, **dict(scenario_parameters(scenario)))


def build(spec: ControllerSpec, scenario: ScenarioParams) -> Controller:
    """A fresh controller of ``spec`` for (seeded) ``scenario``."""
    if spec.params is None:
        return make_controller(spec.name, scenario)
    if spec.name == "ampc":
        return AmpcController(for_scenario(spec.params, scenario))
    kind = BaselineKind(spec.name)
    params = dataclasses.replace(BaselineNodeParams(), **{spec.name: spec.params})
    if spec.drogue_lead_s is None:
        return build_controller(params, kind)
    params = dataclasses.replace(params, drogue_estimate=DrogueEstimate.FILTERED_PREDICTED,
                                 drogue_lead_s=spec.drogue_lead_s)
    return build_controller(params, kind,
                            estimator=ampc_drogue_estimate(scenario, spec.drogue_lead_s))


def fly(job: tuple[ControllerSpec, ScenarioParams, int]) -> RunResult:
    """One run of ``scenario.with_seed(seed)`` with ``spec``'s controller (the pool's work)."""
    spec, scenario, seed = job
    if spec.params is None:
        return run_one(scenario, spec.name, seed)
    seeded = scenario.with_seed(seed)
    rendezvous = (
        make_controller(RENDEZVOUS_NAME, seeded) if seeded.phase is MissionPhase.FULL else None
    )
    result = run_mission(seeded, build(spec, seeded), rendezvous)
    return RunResult(seed, spec.name, compute_metrics(result.trace))


def fly_campaign(spec: ControllerSpec, scenario: ScenarioParams, seeds: Sequence[int], *,
                 workers: int = 2, progress: bool = True,
                 desc: str | None = None) -> list[RunResult]:
    """One :class:`RunResult` per seed, in seed order, over ``workers`` processes (1: here)."""
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    jobs = [(spec, scenario, int(s)) for s in seeds]
    label = desc if desc is not None else spec.name
    return map_with_progress(fly, jobs, workers, label, progress)
