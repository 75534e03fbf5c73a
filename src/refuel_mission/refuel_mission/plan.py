"""The mission plan: one scenario turned into everything a run needs (DESIGN §1, §4).

:func:`plan_mission` is the only place that decides, from a scenario, the mode switch's
thresholds and start mode, which controllers run, the tanker track the errors are taken in, how
long the run goes on after CONTACT or BREAKAWAY, the plant's integration substeps and the
hose-drogue model. The launch of the node graph (:mod:`refuel_bringup.scenario`) hands each
node its part of the plan as parameters; the in-process runner
(:mod:`refuel_mission.inprocess`) uses the same plan directly. So the two cannot drift apart:
the equivalence tests fly both from one plan.

The node YAMLs (``sim_node.yaml``, ``drogue_node.yaml``) are read here too, so an edit to a
shipped node file changes the graph and the in-process runner alike.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from refuel_core.config_files import node_config_file
from refuel_core.constants import DOCKING_ONLY_HYSTERESIS_M, STREAM_STALE_AFTER_S
from refuel_core.params import load_params
from refuel_core.records import Mode
from refuel_core.scenario import MissionPhase, ScenarioParams
from refuel_drogue_node.hose_params import HoseDrogueParams
from refuel_drogue_node.node import NODE_NAME as DROGUE_NODE
from refuel_drogue_node.node import DrogueNodeParams
from refuel_sim_node.jsbsim_plant import PlantParams
from refuel_sim_node.node import NODE_NAME as SIM_NODE
from refuel_sim_node.node import SimNodeParams

from refuel_mission.mode_switch import ModeSwitchParams

#: The rendezvous controller of FULL missions (the SAC policy, paper §3).
RENDEZVOUS_CONTROLLER = "sac"
#: Real time: wall-clock age after which a controller's command or the drogue is stale [s]
#: (the same bound as in sim time: refuel_core.constants.STREAM_STALE_AFTER_S).
REALTIME_STALE_AFTER_S = STREAM_STALE_AFTER_S
#: How far before the scenario's time limit the mode switch's own limit lies [control periods]:
#: between the run's last decision (one period before) and the one before it (two periods).
TIME_LIMIT_LEAD_PERIODS = 1.5
#: Placeholder scenario file for reading a node YAML whose scenario comes from the plan itself.
_PLAN_SCENARIO_FILE = "<mission plan>"


@dataclass(frozen=True)
class MissionPlan:
    """Everything one run needs besides the controllers' own YAML.

    ``controllers`` are the names whose commands the mode switch waits for at every step (the
    rendezvous controller first for a FULL mission); ``end_hold_s`` is the simulated time flown
    after the mode switch reports CONTACT or BREAKAWAY [s].
    """

    scenario: ScenarioParams
    start_mode: Mode
    switch: ModeSwitchParams
    controllers: tuple[str, ...]
    end_hold_s: float
    plant: PlantParams
    hose: HoseDrogueParams

    @property
    def full(self) -> bool:
        """True for a mission from the observation area (rendezvous, then docking)."""
        return self.scenario.phase is MissionPhase.FULL

    @property
    def docking_controller(self) -> str:
        """The controller of the last 10 m."""
        return self.switch.docking_controller

    @property
    def rendezvous_controller(self) -> str | None:
        """The rendezvous controller of a FULL mission, else None."""
        return self.switch.rendezvous_controller if self.full else None

    def mode_switch_parameters(self, realtime: bool = False) -> tuple[tuple[str, Any], ...]:
        """mode_switch_node's parameters, as (name, value) pairs (``realtime``: judged on the
        wall clock, with :data:`REALTIME_STALE_AFTER_S`)."""
        s = self.switch
        timing = realtime_mode_switch_parameters() if realtime else ()
        return (
            *timing,
            ("start_mode", self.start_mode.value),
            ("tanker_track_rad", self.scenario.tanker_track_rad),
            ("switch.rendezvous_controller", s.rendezvous_controller),
            ("switch.docking_controller", s.docking_controller),
            ("switch.hysteresis_m", s.hysteresis_m),
            ("switch.time_limit_s", s.time_limit_s),
            ("switch.capture_closure_max_mps", s.capture_closure_max_mps),
        )

    def sim_parameters(
        self, scenario_file: Path, realtime: bool = False
    ) -> tuple[tuple[str, Any], ...]:
        """sim_node's parameters besides its YAML: the scenario, the end of the run, and
        whether it steps on the wall clock instead of in lockstep."""
        pacing = realtime_sim_parameters() if realtime else ()
        return (
            ("scenario_file", str(scenario_file)),
            ("end_hold_s", self.end_hold_s),
            ("wait_for_start", True),
            *pacing,
        )

    def drogue_parameters(self, scenario_file: Path) -> tuple[tuple[str, Any], ...]:
        """drogue_node's parameters besides its YAML."""
        return (("scenario_file", str(scenario_file)),)


def realtime_sim_parameters() -> tuple[tuple[str, Any], ...]:
    """sim_node in real time: stepped by its wall-clock timer, never waiting for a command."""
    return (("lockstep", False),)


def realtime_mode_switch_parameters() -> tuple[tuple[str, Any], ...]:
    """mode_switch_node in real time: staleness on the wall clock (REALTIME_STALE_AFTER_S)."""
    return (("realtime", True), ("switch.stale_after_s", REALTIME_STALE_AFTER_S))


def plan_mission(
    scenario: ScenarioParams,
    docking_controller: str | None = None,
    rendezvous_controller: str = RENDEZVOUS_CONTROLLER,
) -> MissionPlan:
    """The plan of one run of ``scenario``; ``docking_controller`` overrides the scenario's
    (a registry name, or the ``name`` of a plug-in controller)."""
    docking = scenario.docking_controller if docking_controller is None else docking_controller
    full = scenario.phase is MissionPhase.FULL
    sim = load_params(
        SimNodeParams,
        SIM_NODE,
        params_file=node_config_file("refuel_sim_node", SIM_NODE),
        overrides=[f"scenario_file:={_PLAN_SCENARIO_FILE}"],
    )
    drogue = load_params(
        DrogueNodeParams,
        DROGUE_NODE,
        params_file=node_config_file("refuel_drogue_node", DROGUE_NODE),
        overrides=[f"scenario_file:={_PLAN_SCENARIO_FILE}"],
    )
    defaults = ModeSwitchParams()
    switch = replace(
        defaults,
        rendezvous_controller=rendezvous_controller,
        docking_controller=docking,
        # The switch breaks away once t > time_limit_s; the run's last decision is one period
        # before the scenario's limit (the plant then takes its last step), so the limit the
        # switch judges lies between the last two decisions: an unfinished mission ends in
        # BREAKAWAY (time_limit), not undecided.
        time_limit_s=scenario.time_limit_s - TIME_LIMIT_LEAD_PERIODS * scenario.control_period_s,
        hysteresis_m=defaults.hysteresis_m if full else DOCKING_ONLY_HYSTERESIS_M,
        # The strike guard judges the same closure window as the drogue's capture.
        capture_closure_max_mps=drogue.hose.capture.closure_max_mps,
    )
    return MissionPlan(
        scenario=scenario,
        start_mode=Mode.RENDEZVOUS if full else Mode.DOCKING,
        switch=switch,
        controllers=(rendezvous_controller, docking) if full else (docking,),
        end_hold_s=sim.end_hold_s,
        plant=PlantParams(fdm_substeps=sim.fdm_substeps),
        hose=drogue.hose,
    )
