"""Parameters of the baseline node (ROS-free): which baseline flies, and every baseline's gains.

YAML layout (``config/baseline_node.yaml``)::

    baseline_node:
      ros__parameters:
        controller: pid            # pid | fuzzy_pid | ndi
        pid: {...}                 # PidParams
        fuzzy_pid: {pid: {...}, fuzzy: {...}}
        ndi: {...}                 # NdiParams
        drogue_estimate: raw       # raw | filtered_predicted (the AMPC's drogue estimate)
        drogue_lead_s: 0.5         # how far ahead the predicted drogue is tracked
        engagement: {...}          # EngagementParams: standby while far, restart at 10 m

The tuning study (``python -m experiments.baselines.tuning``) writes a file of the same layout.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from refuel_core.params import ParameterError, load_params, param
from refuel_core.records import Controller

from refuel_baseline_node.drogue_estimate import (
    DrogueEstimate,
    DrogueEstimator,
    EstimatedDrogueController,
)
from refuel_baseline_node.engagement import BumplessEngagement, EngagementParams
from refuel_baseline_node.fuzzy_pid import FuzzyPidController, FuzzyPidParams
from refuel_baseline_node.ndi import NdiController, NdiParams
from refuel_baseline_node.pid import PidController, PidParams

#: The node's name, and the YAML section it reads.
NODE_NAME = "baseline_node"
#: Default look-ahead of the predicted drogue a baseline tracks [s]: half a second, about the
#: phase lag of the baselines' outer position loops at the hose's 0.3-0.5 Hz whipping
#: (position bandwidths 0.4-0.9 rad/s, config/baseline_node.yaml). Not the tuned value: on
#: tuning seeds 1000-1005 every lead above 0 raised the shipped gains' cost
#: (experiments/baselines/fair_lead.py, results/fair_lead.md); 0.5 s keeps the predictor in
#: play, and the fair gains were retuned at it (config/baseline_node_fair.yaml).
DEFAULT_DROGUE_LEAD_S = 0.5
#: Longest look-ahead [s]: the AMPC's horizon (20 steps of 0.1 s, paper Table 1).
MAX_DROGUE_LEAD_S = 2.0


class BaselineKind(enum.Enum):
    """Which baseline flies the docking phase."""

    PID = "pid"
    FUZZY_PID = "fuzzy_pid"
    NDI = "ndi"


@dataclass(frozen=True)
class BaselineNodeParams:
    """Parameters of baseline_node (YAML ``baseline_node: ros__parameters:``)."""

    controller: BaselineKind = param(BaselineKind.PID, "pid | fuzzy_pid | ndi")
    pid: PidParams = param(PidParams(), "conventional cascaded PID")
    fuzzy_pid: FuzzyPidParams = param(FuzzyPidParams(), "fuzzy gain-scheduled PID")
    ndi: NdiParams = param(NdiParams(), "nonlinear dynamic inversion")
    drogue_estimate: DrogueEstimate = param(
        DrogueEstimate.RAW, "the drogue the baseline tracks: raw (as measured, the paper's "
        "baselines) or filtered_predicted (the AMPC's drogue filter and predictor, "
        "drogue_lead_s ahead; refuel_baseline_node.drogue_estimate)")
    drogue_lead_s: float = param(
        DEFAULT_DROGUE_LEAD_S, "look-ahead of the predicted drogue under filtered_predicted [s]",
        low=0.0, high=MAX_DROGUE_LEAD_S)
    engagement: EngagementParams = param(
        EngagementParams(), "behind a rendezvous controller: standby while far, restart at the "
        "handover range (refuel_baseline_node.engagement; enabled by the mission plan in a "
        "whole mission)")


def build_controller(params: BaselineNodeParams, kind: BaselineKind | None = None,
                     estimator: DrogueEstimator | None = None) -> Controller:
    """The baseline ``kind`` (default: ``params.controller``) with its parameters, flying on
    ``estimator``'s drogue when ``params.drogue_estimate`` is ``filtered_predicted``, behind
    :class:`~refuel_baseline_node.engagement.BumplessEngagement` when ``params.engagement`` is
    enabled (a whole mission: the gate judges the drogue as measured, and its restart starts the
    drogue estimate afresh with the baseline).

    Raises:
        ParameterError: ``drogue_estimate`` is ``filtered_predicted`` and no ``estimator`` is
            given (it is the AMPC's, which refuel_mission.registry supplies), or ``raw`` with
            an ``estimator`` (it would be ignored).
    """
    chosen = params.controller if kind is None else kind
    inner: Controller
    if chosen is BaselineKind.PID:
        inner = PidController(params.pid)
    elif chosen is BaselineKind.FUZZY_PID:
        inner = FuzzyPidController(params.fuzzy_pid)
    else:
        inner = NdiController(params.ndi)
    flown: Controller = inner
    if params.drogue_estimate is DrogueEstimate.RAW:
        if estimator is not None:
            raise ParameterError("drogue_estimate", "is raw: a drogue estimator would be unused")
    elif estimator is None:
        raise ParameterError(
            "drogue_estimate", "filtered_predicted needs the AMPC's drogue estimate: build the "
            "baseline through refuel_mission.registry (make_controller, or the mission's "
            "controller_node), not baseline_node alone")
    else:
        flown = EstimatedDrogueController(inner, estimator)
    if params.engagement.enabled:
        return BumplessEngagement(flown, params.engagement)
    return flown


def default_params_file() -> Path:
    """The package's config/baseline_node.yaml (source tree or installed share)."""
    here = Path(__file__).resolve().parent.parent / "config" / "baseline_node.yaml"
    if here.is_file():
        return here
    share = Path(str(resources.files("refuel_baseline_node"))).parent
    return share / "config" / "baseline_node.yaml"


def load_baseline_params(params_file: str | Path | None = None,
                         overrides: Sequence[str] = ()) -> BaselineNodeParams:
    """BaselineNodeParams from the YAML (default: the package's) and ``name:=value`` overrides."""
    path = default_params_file() if params_file is None else Path(params_file)
    return load_params(BaselineNodeParams, NODE_NAME, params_file=path, overrides=overrides)
