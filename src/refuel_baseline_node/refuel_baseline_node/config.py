"""Parameters of the baseline node (ROS-free): which baseline flies, and every baseline's gains.

YAML layout (``config/baseline_node.yaml``)::

    baseline_node:
      ros__parameters:
        controller: pid            # pid | fuzzy_pid | ndi
        pid: {...}                 # PidParams
        fuzzy_pid: {pid: {...}, fuzzy: {...}}
        ndi: {...}                 # NdiParams

The tuning study (``python -m experiments.baselines.tuning``) writes a file of the same layout.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from refuel_core.params import load_params, param
from refuel_core.records import Controller

from refuel_baseline_node.fuzzy_pid import FuzzyPidController, FuzzyPidParams
from refuel_baseline_node.ndi import NdiController, NdiParams
from refuel_baseline_node.pid import PidController, PidParams

#: The node's name, and the YAML section it reads.
NODE_NAME = "baseline_node"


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


def build_controller(params: BaselineNodeParams, kind: BaselineKind | None = None) -> Controller:
    """The baseline ``kind`` (default: ``params.controller``) with its parameters."""
    chosen = params.controller if kind is None else kind
    if chosen is BaselineKind.PID:
        return PidController(params.pid)
    if chosen is BaselineKind.FUZZY_PID:
        return FuzzyPidController(params.fuzzy_pid)
    return NdiController(params.ndi)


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
