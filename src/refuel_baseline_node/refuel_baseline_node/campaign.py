"""Controllers built from parameter dataclasses, flown through the shared mission runner.

A thin adapter over :mod:`refuel_evaluation.campaign`: that module flies controllers *by name*
with the parameters of their package YAML; tuning must fly candidate gain sets that are in no
YAML, so here a :class:`ControllerSpec` names a controller (``pid``, ``fuzzy_pid``, ``ndi`` or
``ampc``) and carries its frozen parameters (it pickles across processes; every run builds a
fresh controller from it). Each run is :func:`refuel_mission.inprocess.run_docking` (mode
switch, message conversion: the node graph's code path) for ``scenario.with_seed(seed)`` with
:func:`refuel_evaluation.metrics.compute_metrics`, returned as the shared
:class:`refuel_evaluation.campaign.RunResult`, so the figures are those of every other campaign
(the AMPC's evaluation included). The wind, crosswind included, comes from the scenario alone.

:func:`run_campaign` flies one run per seed in a ``multiprocessing`` pool and returns the results
in seed order, so they do not depend on the number of workers.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from refuel_evaluation.metrics import compute_metrics
from refuel_evaluation.campaign import RunResult
from refuel_core.records import Controller
from refuel_core.scenario import ScenarioParams
from tqdm import tqdm

from refuel_baseline_node.fuzzy_pid import FuzzyPidController, FuzzyPidParams
from refuel_baseline_node.ndi import NdiController, NdiParams
from refuel_baseline_node.pid import PidController, PidParams

#: Names accepted by :func:`make_controller` (and the scripts' ``--controller``).
CONTROLLER_NAMES = ("pid", "fuzzy_pid", "ndi", "ampc")


class ControllerUnavailableError(RuntimeError):
    """The requested controller cannot be built here (its package is not installed)."""


@dataclass(frozen=True)
class ControllerSpec:
    """A controller by name with its parameter dataclass (``PidParams``, ``FuzzyPidParams``,
    ``NdiParams`` or ``AmpcParams``)."""

    name: str
    params: Any

    def __post_init__(self) -> None:
        if self.name not in CONTROLLER_NAMES:
            raise ValueError(f"unknown controller {self.name!r}; choose from {CONTROLLER_NAMES}")


def default_params(name: str) -> Any:
    """The default parameters of controller ``name`` (the AMPC's from its package YAML)."""
    if name == "pid":
        return PidParams()
    if name == "fuzzy_pid":
        return FuzzyPidParams()
    if name == "ndi":
        return NdiParams()
    if name == "ampc":
        try:
            from refuel_ampc_node.params import load_ampc_params
        except ImportError as exc:
            raise ControllerUnavailableError(f"the AMPC is not installed: {exc}") from exc
        return load_ampc_params()
    raise ValueError(f"unknown controller {name!r}; choose from {CONTROLLER_NAMES}")


def make_controller(spec: ControllerSpec) -> Controller:
    """A fresh controller built from ``spec``."""
    if spec.name == "pid":
        return PidController(spec.params)
    if spec.name == "fuzzy_pid":
        return FuzzyPidController(spec.params)
    if spec.name == "ndi":
        return NdiController(spec.params)
    try:
        from refuel_ampc_node.controller import AmpcController
    except ImportError as exc:
        raise ControllerUnavailableError(f"the AMPC is not installed: {exc}") from exc
    controller: Controller = AmpcController(spec.params)
    return controller


def run_one(job: tuple[ControllerSpec, ScenarioParams]) -> RunResult:
    """Fly one docking run of an already seeded scenario (the pool's work function)."""
    # Imported here: the runner converts every record through the message layer, which the
    # ROS-free core modules must not pull in at import time (tests/test_core_purity.py).
    from refuel_mission.inprocess import run_docking

    spec, scenario = job
    result = run_docking(scenario, make_controller(spec))
    return RunResult(scenario.seed, spec.name, compute_metrics(result.trace))


def run_campaign(spec: ControllerSpec, scenario: ScenarioParams, seeds: Sequence[int], *,
                 workers: int = 2, progress: bool = True,
                 desc: str | None = None) -> list[RunResult]:
    """One :class:`RunResult` per seed (in seed order), ``workers`` processes (1: this one)."""
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    jobs = [(spec, scenario.with_seed(int(s))) for s in seeds]
    label = desc if desc is not None else spec.name
    if workers == 1 or len(jobs) <= 1:
        return list(tqdm((run_one(j) for j in jobs), total=len(jobs), desc=label,
                         disable=not progress))
    # Build one controller here first: what it caches per process (the fuzzy surfaces) is then
    # inherited by the forked workers instead of being recomputed in each.
    make_controller(spec)
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(processes=workers) as pool:
        return list(tqdm(pool.imap(run_one, jobs), total=len(jobs), desc=label,
                         disable=not progress))
