"""The one controller registry: every controller, in the graph and in process, is built here.

``make_controller(name, scenario)`` takes

- a built-in name: ``ampc``, ``pid``, ``fuzzy_pid``, ``ndi`` (docking) or ``sac`` (rendezvous),
  built from the same YAML their nodes read (``config/<node>.yaml``, tuned gains included), so
  in-process campaigns and graph runs fly the same law;
- the name of an entry point in the group ``refuel.controllers`` (:data:`ENTRY_POINT_GROUP`) of
  an installed distribution: the entry point loads a callable ``f(scenario) -> Controller``;
- ``package.module:callable`` (:data:`SPEC_SEPARATOR`): the callable is imported and called the
  same way, with no installation step;
- a built-in *variant* (:data:`VARIANTS`): a built-in with some of its node parameters
  overridden (the AMPC ablations ``ampc_no_observer``, ``ampc_no_predictor``,
  ``ampc_no_wave_off``, ``ampc_no_ltv``, ``ampc_paper``; the baselines on the AMPC's drogue
  estimate ``pid_fair``, ``fuzzy_pid_fair``, ``ndi_fair``; the PIDs without anti-windup
  ``pid_no_anti_windup``, ``fuzzy_pid_no_anti_windup``). A variant's overrides are node
  parameters (:func:`node_parameters`), so in the graph it flies in its base's node with those
  parameters; it keeps its base's name and topic (``/ampc/actuator_cmd``), and reports name it
  by the variant.

Names of plug-in controllers. A controller's ``name`` attribute is its identity on the graph: it
publishes ``/<name>/actuator_cmd`` with ``source = name``, the mode switch listens there, and
reports and traces use it. A plug-in keeps its own ``name``; it must be one ROS topic token
(letters, digits, ``_``, not starting with a digit) and must not be a built-in or reserved name
(:data:`RESERVED_NAMES`: ``receiver`` would publish straight onto the plant's command topic).
:func:`controller_source` gives the name a spec publishes as. An entry point's name and its
controller's ``name`` need not agree, although using one name for both is least surprising.

Every failure is a :class:`ControllerError` (a ``ValueError``) whose message names the spec at
fault and, for an unknown name, lists :func:`available_controllers`.
"""

from __future__ import annotations

import importlib
import json
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points
from typing import Any

import yaml
from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.drogue_estimate import AmpcDrogueEstimate
from refuel_ampc_node.node import NODE_NAME as AMPC_NODE
from refuel_ampc_node.params import AmpcParams
from refuel_ampc_node.params import scenario_parameters as ampc_scenario_parameters
from refuel_baseline_node.drogue_estimate import DrogueEstimate
from refuel_core.config_files import config_file, node_config_file
from refuel_core.params import load_params, load_yaml
from refuel_core.records import Controller
from refuel_core.scenario import MissionPhase, ScenarioParams
from refuel_graph.names import InvalidNameError, validate_node_name
from refuel_sac_node.node import SacNodeParams, load_policy
from refuel_sac_node.policy import SacRendezvousController

from refuel_baseline_node.config import NODE_NAME as BASELINE_NODE
from refuel_baseline_node.config import BaselineNodeParams, build_controller
from refuel_sac_node.config import NODE_NAME as SAC_NODE

#: A controller factory: the scenario of the run in, a fresh controller out.
ControllerFactory = Callable[[ScenarioParams], Controller]

#: Baselines hosted by baseline_node.
BASELINE_NAMES = ("pid", "fuzzy_pid", "ndi")
#: The AMPC, hosted by ampc_node.
AMPC_NAME = "ampc"
#: Built-in docking controllers.
CONTROLLER_NAMES = (AMPC_NAME, *BASELINE_NAMES)
#: The rendezvous controller of FULL missions.
RENDEZVOUS_NAME = "sac"
#: Every built-in controller name.
BUILTIN_NAMES = (*CONTROLLER_NAMES, RENDEZVOUS_NAME)
#: Each baseline's control-period parameter in baseline_node's YAML [s].
_BASELINE_PERIOD_PARAMETER = {
    "pid": "pid.dt_s",
    "fuzzy_pid": "fuzzy_pid.pid.dt_s",
    "ndi": "ndi.dt_s",
}
#: Baseline parameter that puts the AMPC's drogue estimate in front of a baseline
#: (refuel_baseline_node.drogue_estimate).
DROGUE_ESTIMATE_PARAMETER = "drogue_estimate"
#: Baseline parameter that makes a baseline stand by while far and restart at the handover
#: range (refuel_baseline_node.engagement): true in a whole mission, where it flies behind the
#: SAC rendezvous.
ENGAGEMENT_PARAMETER = "engagement.enabled"


@dataclass(frozen=True)
class ControllerVariant:
    """A built-in controller (``base``) with node parameters overridden (``parameters``:
    (name, value) pairs of the base's node YAML, applied after the scenario's), and what it is
    for (``description``, for reports)."""

    name: str
    base: str
    parameters: tuple[tuple[str, Any], ...]
    description: str
    #: Further YAML files of the base's package ``config/`` read after its node YAML (and
    #: before ``parameters``): a baseline retuned for the variant keeps its gains there.
    config_files: tuple[str, ...] = ()


#: The AMPC's extras beyond paper §4, each with the value that switches it off (the extras are
#: described in refuel_ampc_node/README.md and config/ampc_node.yaml).
AMPC_EXTRAS_OFF: tuple[tuple[str, Any], ...] = (
    ("drogue_predictor", "hold"),
    ("wave_off_range_m", 0.0),
    ("ltv_points", 0),
    ("bank_feedforward", False),
    ("affine_model", False),
    ("discretisation", "euler"),
    ("closure_gate_window_m", (0.0, 0.0)),
)
#: The fair-baseline parameters: the AMPC's drogue filter and predictor (the look-ahead and
#: the gains retuned on it are in :data:`FAIR_CONFIG_FILE`).
_FAIR = ((DROGUE_ESTIMATE_PARAMETER, "filtered_predicted"),)
#: The fair baselines' gains, retuned on the AMPC's drogue estimate with the budget of the
#: shipped gains (refuel_baseline_node/config/baseline_node_fair.yaml, its header).
FAIR_CONFIG_FILE = "baseline_node_fair.yaml"

#: Built-in variants by name (module docstring).
VARIANTS: dict[str, ControllerVariant] = {
    v.name: v
    for v in (
        ControllerVariant("ampc_no_observer", AMPC_NAME, (("observer_enabled", False),),
                          "AMPC without the incremental observer (d_hat = 0)"),
        ControllerVariant("ampc_no_predictor", AMPC_NAME, (("drogue_predictor", "hold"),),
                          "AMPC without the drogue predictor (drogue held where it is seen)"),
        ControllerVariant("ampc_no_wave_off", AMPC_NAME, (("wave_off_range_m", 0.0),),
                          "AMPC without the wave-off"),
        ControllerVariant("ampc_no_ltv", AMPC_NAME, (("ltv_points", 0),),
                          "AMPC without relinearisation along the horizon (one model per cycle)"),
        ControllerVariant(
            "ampc_paper", AMPC_NAME, AMPC_EXTRAS_OFF,
            "AMPC in the paper's form only: Jacobian linearisation at the current state, Euler "
            "discretisation, incremental observer, QP with the paper's constraints; no drogue "
            "predictor, wave-off, LTV horizon, bank feedforward, affine term or closure gate"),
        *(ControllerVariant(f"{b}_fair", b, _FAIR,
                            f"{b} on the AMPC's drogue estimate (filter and predictor), "
                            "gains retuned on it", (FAIR_CONFIG_FILE,))
          for b in ("pid", "fuzzy_pid", "ndi")),
        ControllerVariant("pid_no_anti_windup", "pid", (("pid.anti_windup", "off"),),
                          "PID with its anti-windup off (the windup of paper §5.3.2)"),
        ControllerVariant("fuzzy_pid_no_anti_windup", "fuzzy_pid",
                          (("fuzzy_pid.pid.anti_windup", "off"),),
                          "fuzzy PID with its anti-windup off (the windup of paper §5.3.2)"),
    )
}


#: Names a plug-in controller may not take: the built-ins and their variants (their topics are
#: taken) and the first tokens of the graph's other topics (``/receiver/actuator_cmd`` is the
#: plant's input).
RESERVED_NAMES = (*BUILTIN_NAMES, *VARIANTS, "baseline", "receiver", "tanker", "drogue",
                  "guidance", "refuel")


def variant_of(name: str) -> ControllerVariant | None:
    """The built-in variant ``name``, or None when ``name`` is not one."""
    return VARIANTS.get(name.strip()) if isinstance(name, str) else None


def base_name(name: str) -> str:
    """The built-in a variant flies as (its base), else ``name`` itself."""
    variant = variant_of(name)
    return variant.base if variant is not None else name.strip()


#: Entry-point group of plug-in controllers (``[project.entry-points."refuel.controllers"]``).
ENTRY_POINT_GROUP = "refuel.controllers"
#: Separates the module from the callable in a ``package.module:callable`` spec.
SPEC_SEPARATOR = ":"


class ControllerError(ValueError):
    """A controller name or spec that cannot be built; the message names it."""


def node_parameters(name: str, scenario: ScenarioParams) -> tuple[tuple[str, Any], ...]:
    """What ``scenario`` sets on the built-in controller ``name``, as (parameter, value) pairs:
    the same pairs go to its node in the graph (launch parameters over its YAML) and to
    :func:`make_controller` in process (overrides over the same YAML).

    The control period reaches every law that integrates or differentiates per tick: the
    baselines' ``dt_s`` and the SAC tracker's rate. The AMPC measures its tick from the receiver
    state's time (its ``dt_s`` is the MPC's own prediction step), so it takes the tanker track
    and whether the drogue is measured only. A baseline also learns whether it flies behind the
    SAC rendezvous (:data:`ENGAGEMENT_PARAMETER`: a scenario of phase ``full``); the AMPC
    restarts at the handover range by itself.
    """
    variant = variant_of(name)
    if variant is not None:
        return (*node_parameters(variant.base, scenario), *variant.parameters)
    period_s = scenario.control_period_s
    if name == AMPC_NAME:
        return ampc_scenario_parameters(scenario)
    if name in BASELINE_NAMES:
        return (
            ("controller", name),
            (_BASELINE_PERIOD_PARAMETER[name], period_s),
            (ENGAGEMENT_PARAMETER, scenario.phase is MissionPhase.FULL),
        )
    if name == RENDEZVOUS_NAME:
        return (
            ("tanker_track_rad", scenario.tanker_track_rad),
            ("tracker_rate_hz", 1.0 / period_s),
        )
    raise _unknown(name)


def _override_value(value: Any) -> str:
    """``value`` as the YAML text of a ``name:=value`` override that reads back as ``value``: a
    string as it is unless YAML would read it as something else (``off`` is a bool), then
    quoted; anything else as JSON (a subset of YAML: ``true``, ``[0.0, 0.0]``)."""
    if isinstance(value, str):
        try:
            reads_back = load_yaml(value) == value
        except yaml.YAMLError:
            reads_back = False
        return value if reads_back else json.dumps(value)
    return json.dumps(value)


def _overrides(pairs: tuple[tuple[str, Any], ...]) -> list[str]:
    return [f"{key}:={_override_value(value)}" for key, value in pairs]


def _ampc_params(scenario: ScenarioParams,
                 extra: tuple[tuple[str, Any], ...] = ()) -> AmpcParams:
    """The AMPC's parameters for ``scenario``, ``extra`` (name, value) pairs on top."""
    return load_params(
        AmpcParams,
        AMPC_NODE,
        params_file=node_config_file("refuel_ampc_node", AMPC_NODE),
        overrides=_overrides((*node_parameters(AMPC_NAME, scenario), *extra)),
    )


def ampc_drogue_estimate(scenario: ScenarioParams, lead_s: float) -> AmpcDrogueEstimate:
    """The drogue estimate of the AMPC ``scenario`` would fly (the shipped AMPC's filter and
    predictor), predicting ``lead_s`` [s] ahead, for a baseline to track."""
    return AmpcDrogueEstimate(_ampc_params(scenario), scenario.tanker().velocity_ned_mps, lead_s)


def _build_baseline(base: str, scenario: ScenarioParams,
                    extra: tuple[tuple[str, Any], ...] = (),
                    config_files: tuple[str, ...] = ()) -> Controller:
    """The baseline ``base`` for ``scenario``, ``config_files`` of its package and ``extra``
    pairs on top; with ``drogue_estimate: filtered_predicted`` it flies on
    :func:`ampc_drogue_estimate`."""
    files = [node_config_file("refuel_baseline_node", BASELINE_NODE)]
    files += [config_file("refuel_baseline_node", name) for name in config_files]
    params = load_params(
        BaselineNodeParams,
        BASELINE_NODE,
        params_file=files,
        overrides=_overrides((*node_parameters(base, scenario), *extra)),
    )
    estimator = None
    if params.drogue_estimate is DrogueEstimate.FILTERED_PREDICTED:
        estimator = ampc_drogue_estimate(scenario, params.drogue_lead_s)
    return build_controller(params, estimator=estimator)


def build_variant(variant: ControllerVariant, scenario: ScenarioParams) -> Controller:
    """A fresh controller of ``variant`` (a built-in docking controller with its parameters on
    top of what ``scenario`` sets) for ``scenario``: the named :data:`VARIANTS`, or one made
    for a study (for example another ``drogue_lead_s``).

    Raises:
        ControllerError: the base is not a built-in docking controller.
        ParameterError: a parameter is unknown or out of its bounds (named).
    """
    if variant.base == AMPC_NAME:
        if variant.config_files:
            raise ControllerError(f"variant {variant.name!r}: config_files are for baselines")
        return AmpcController(_ampc_params(scenario, variant.parameters))
    if variant.base in BASELINE_NAMES:
        return _build_baseline(variant.base, scenario, variant.parameters, variant.config_files)
    raise ControllerError(
        f"variant {variant.name!r}: base {variant.base!r} is not a built-in docking controller "
        f"({', '.join(CONTROLLER_NAMES)})"
    )


def _variant_factory(variant: ControllerVariant) -> ControllerFactory:
    def factory(scenario: ScenarioParams) -> Controller:
        return build_variant(variant, scenario)

    return factory


def _baseline(name: str) -> ControllerFactory:
    def factory(scenario: ScenarioParams) -> Controller:
        return _build_baseline(name, scenario)

    return factory


def _sac(scenario: ScenarioParams) -> Controller:
    params = load_params(
        SacNodeParams,
        SAC_NODE,
        params_file=node_config_file("refuel_sac_node", SAC_NODE),
        overrides=_overrides(node_parameters(RENDEZVOUS_NAME, scenario)),
    )
    return SacRendezvousController(load_policy(params.policy_path), params, scenario.tanker())


#: Built-in factories by name.
BUILTINS: dict[str, ControllerFactory] = {
    AMPC_NAME: lambda scenario: AmpcController(_ampc_params(scenario)),
    **{name: _baseline(name) for name in BASELINE_NAMES},
    RENDEZVOUS_NAME: _sac,
}
#: Factories of the built-in variants (each its base's factory with the variant's parameters).
VARIANT_FACTORIES: dict[str, ControllerFactory] = {
    name: _variant_factory(v) for name, v in VARIANTS.items()
}


def is_spec(name: str) -> bool:
    """True when ``name`` is a ``package.module:callable`` spec rather than a registered name."""
    return SPEC_SEPARATOR in name


def is_builtin(name: str) -> bool:
    """True for the built-in controllers (hosted by their own nodes in the graph)."""
    return name in BUILTINS


def _plugin_entry_points() -> dict[str, EntryPoint]:
    """Installed entry points of :data:`ENTRY_POINT_GROUP` by name; one shadowing a built-in
    is skipped with a warning (the built-in wins)."""
    found: dict[str, EntryPoint] = {}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in BUILTINS:
            warnings.warn(
                f"entry point {ep.name!r} ({ep.value}) in {ENTRY_POINT_GROUP} shadows a built-in "
                "controller and is ignored",
                stacklevel=2,
            )
            continue
        found.setdefault(ep.name, ep)
    return found


def available_controllers() -> tuple[str, ...]:
    """Every controller name :func:`make_controller` takes: the built-ins, their variants, then
    the installed plug-ins (entry points) in alphabetical order. ``module:callable`` specs come
    on top."""
    return (*BUILTIN_NAMES, *VARIANTS, *sorted(_plugin_entry_points()))


def _unknown(name: str) -> ControllerError:
    names = ", ".join(available_controllers())
    return ControllerError(
        f"unknown controller {name!r}; choose one of {names}, or give package.module:callable"
    )


def _import_spec(spec: str) -> object:
    module_name, _, attr = spec.partition(SPEC_SEPARATOR)
    if not module_name or not attr:
        raise ControllerError(f"controller {spec!r}: expected package.module:callable")
    try:
        target: object = importlib.import_module(module_name)
    except ImportError as exc:
        raise ControllerError(f"controller {spec!r}: cannot import {module_name!r}: {exc}") from exc
    for part in attr.split("."):
        try:
            target = getattr(target, part)
        except AttributeError:
            raise ControllerError(
                f"controller {spec!r}: module {module_name!r} has no attribute {attr!r}"
            ) from None
    return target


def _load_entry_point(ep: EntryPoint) -> object:
    try:
        return ep.load()
    except Exception as exc:  # any failure of third-party import code names the entry point
        raise ControllerError(
            f"controller {ep.name!r}: entry point {ep.value!r} of {ENTRY_POINT_GROUP} does not "
            f"load: {type(exc).__name__}: {exc}"
        ) from exc


def resolve_factory(name: str) -> ControllerFactory:
    """The factory of ``name`` (built-in, entry point or ``module:callable``), without calling
    it: checks that it exists, imports and is callable.

    Raises:
        ControllerError: unknown name (listing the available ones), a spec that does not import,
            a target that is not callable.
    """
    if not isinstance(name, str) or not name.strip():
        raise _unknown(str(name))
    name = name.strip()
    if name in BUILTINS:
        return BUILTINS[name]
    if name in VARIANT_FACTORIES:
        return VARIANT_FACTORIES[name]
    if is_spec(name):
        target = _import_spec(name)
    else:
        ep = _plugin_entry_points().get(name)
        if ep is None:
            raise _unknown(name)
        target = _load_entry_point(ep)
    if not callable(target):
        raise ControllerError(
            f"controller {name!r}: {type(target).__name__} object is not callable (expected "
            "f(scenario) -> Controller)"
        )
    factory: ControllerFactory = target
    return factory


def check_controller_name(controller_name: object, spec: str) -> str:
    """``controller_name`` if it is a valid name for the plug-in ``spec``: one topic token, not
    reserved (:data:`RESERVED_NAMES`); else :class:`ControllerError`."""
    if not isinstance(controller_name, str):
        raise ControllerError(
            f"controller {spec!r}: its name must be a string, got {type(controller_name).__name__}"
        )
    try:
        validate_node_name(controller_name)
    except InvalidNameError:
        raise ControllerError(
            f"controller {spec!r}: name {controller_name!r} is not a topic token (letters, "
            "digits and '_', not starting with a digit); it becomes /<name>/actuator_cmd"
        ) from None
    if controller_name in RESERVED_NAMES:
        raise ControllerError(
            f"controller {spec!r}: name {controller_name!r} is reserved "
            f"({', '.join(RESERVED_NAMES)})"
        )
    return controller_name


def make_controller(name: str, scenario: ScenarioParams) -> Controller:
    """A fresh controller ``name`` for ``scenario`` (see the module docstring for the names).

    Raises:
        ControllerError: ``name`` cannot be resolved (:func:`resolve_factory`), its factory
            raised, or it returned something that is not a
            :class:`~refuel_core.records.Controller` with a valid name.
    """
    factory = resolve_factory(name)
    key = name.strip()
    if key in BUILTINS or key in VARIANT_FACTORIES:
        return factory(scenario)
    try:
        controller = factory(scenario)
    except ControllerError:
        raise
    except Exception as exc:  # a plug-in's own failure, reported with the plug-in's name
        raise ControllerError(
            f"controller {key!r}: building it raised {type(exc).__name__}: {exc}"
        ) from exc
    if not isinstance(controller, Controller):
        raise ControllerError(
            f"controller {key!r}: returned a {type(controller).__name__}, not a Controller "
            "(needs a name, reset(receiver, drogue) and step(receiver, drogue) -> ControlOutput)"
        )
    check_controller_name(controller.name, key)
    return controller


def controller_source(name: str, scenario: ScenarioParams) -> str:
    """The name ``name`` flies under on the graph (its ``/<source>/actuator_cmd`` topic): the
    built-in name itself, or a plug-in's ``name`` attribute (the plug-in is built once to read
    and validate it; raises :class:`ControllerError` like :func:`make_controller`)."""
    key = name.strip()
    if key in BUILTINS:
        return key
    if key in VARIANTS:
        return VARIANTS[key].base
    return make_controller(key, scenario).name


def docking_source(name: str, scenario: ScenarioParams) -> str:
    """:func:`controller_source` of a controller that is to fly the docking phase: the
    rendezvous controller is refused (the mode switch keeps the two apart)."""
    key = name.strip()
    if key == RENDEZVOUS_NAME:
        docking = [n for n in available_controllers() if n != RENDEZVOUS_NAME]
        raise ControllerError(
            f"controller {key!r} is the rendezvous controller; docking controllers: "
            f"{', '.join(docking)}, or package.module:callable"
        )
    return controller_source(key, scenario)


__all__ = [
    "BASELINE_NAMES",
    "BUILTIN_NAMES",
    "CONTROLLER_NAMES",
    "ENTRY_POINT_GROUP",
    "VARIANTS",
    "ControllerVariant",
    "ampc_drogue_estimate",
    "base_name",
    "build_variant",
    "variant_of",
    "RENDEZVOUS_NAME",
    "RESERVED_NAMES",
    "ControllerError",
    "ControllerFactory",
    "available_controllers",
    "check_controller_name",
    "controller_source",
    "docking_source",
    "is_builtin",
    "is_spec",
    "make_controller",
    "resolve_factory",
]
