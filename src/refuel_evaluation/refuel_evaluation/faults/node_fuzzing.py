"""Suite 4 (nodes): fuzzing of the real nodes' message callbacks, in process.

The sim, drogue, controller host (the PID baseline) and mode switch nodes are constructed on a
private DDS domain, their publishers are replaced by :class:`CapturingPublisher` fakes and their
``_on_*`` handlers are called directly, never spun. Each message is a valid one of the topic for
the node's current lockstep step, then, at random (seeded): one to three numbers replaced by NaN,
+-Inf, huge or random values, frame ids, stamps, arrays and quaternions spoiled
(:func:`refuel_evaluation.faults.fuzzing.mutate`), a wrong ``run_id``, a step far ahead or
behind, a wrong command ``source``. Valid messages are mixed in so that the lockstep advances.

Per node and input topic the figures count the messages, exceptions escaping a handler (must be
0), published messages holding a non-finite number anywhere (must be 0), messages with a wrong
``run_id`` and how many of them the node's gate counted as ``foreign_run`` (must be all), and for
the sim's command topic the non-finite / implausible commands of the node's own run and how many
the gate counted (must be all).
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import os
import signal
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from refuel_core.records import ActuatorCommand as CommandRecord
from refuel_core.rejections import RejectCause, RejectionCounts, command_problem
from refuel_core.scenarios import embedded_scenario_path, load_scenario
from refuel_drogue_node.node import DrogueNode
from refuel_graph.controller_host import ControllerHost
from refuel_graph.runtime import Node
from refuel_graph.testing import pick_domain_id
from refuel_mission.mode_switch_node import ModeSwitchNode
from refuel_mission.registry import make_controller
from refuel_msgs_py import convert
from refuel_msgs_py.gen.refuel_msgs import ModeStatus
from refuel_sim_node.node import SimNode

from refuel_evaluation.faults import fuzzing
from refuel_evaluation.faults.common import Profile, SuiteResult

#: Messages per input topic per node, per profile.
MESSAGES = {Profile.QUICK: 100, Profile.FULL: 10_000}
#: The run identity the nodes are launched with, and a foreign one.
RUN_ID = 7
FOREIGN_RUN_IDS = (0, 8, 2**32, 2**63)
#: Probabilities [-] of each spoiling of a message (independent draws).
P_MUTATE_NUMBERS = 0.5
P_WRONG_RUN = 0.2
P_FAR_STEP = 0.1
P_WRONG_SOURCE = 0.15
#: Steps far ahead of the current one (far behind is step 0 or the previous one).
FAR_AHEAD_STEPS = (1, 1_000, 2**40)
#: Source names no controller of the graph has.
WRONG_SOURCES = ("", "pid", "intruder", "ampc ")
#: Control period used to date generated states [s].
PERIOD_S = 0.02
#: Steps after which generated stamps wrap round.
DATED_STEPS = 1_000_000
#: Longest a handler may take for one message before it counts as hung [s] (wall clock; a
#: lockstep step takes milliseconds).
HANDLER_LIMIT_S = 1.0
#: Controller the host runs in the suite, and the scenario.
CONTROLLER = "pid"
SCENARIO = "default"

Handler = Callable[[Any], None]


class HandlerHungError(Exception):
    """Raised into a handler that ran past :data:`HANDLER_LIMIT_S`."""


def _on_alarm(_signum: int, _frame: Any) -> None:
    raise HandlerHungError(f"no return within {HANDLER_LIMIT_S} s")


@contextmanager
def _watchdog() -> Iterator[None]:
    """Interrupt the block after :data:`HANDLER_LIMIT_S` (SIGALRM; main thread only, elsewhere
    no limit)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGALRM, _on_alarm)
    signal.setitimer(signal.ITIMER_REAL, HANDLER_LIMIT_S)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)


class CapturingPublisher:
    """Stands in for a :class:`~refuel_graph.runtime.Publisher`: counts every message and the
    ones with a non-finite number, judged as published. It keeps none: 10,000 messages per
    topic kept (as deep copies) made the collector's full passes over them take more than
    :data:`HANDLER_LIMIT_S` inside a handler under load, at the same allocation every run."""

    def __init__(self, topic: str) -> None:
        self.topic = topic
        self.published = 0
        self.non_finite = 0

    def publish(self, msg: Any, **_kw: Any) -> None:
        """Count ``msg`` (and whether any number in it is non-finite)."""
        self.published += 1
        self.non_finite += non_finite_numbers(msg) > 0


def non_finite_numbers(msg: Any) -> int:
    """Non-finite floats anywhere in ``msg`` (dataclass fields, lists, nested), recursively."""
    if isinstance(msg, float):
        return 0 if math.isfinite(msg) else 1
    if isinstance(msg, list | tuple):
        return sum(non_finite_numbers(v) for v in msg)
    if dataclasses.is_dataclass(msg) and not isinstance(msg, type):
        return sum(non_finite_numbers(getattr(msg, f.name)) for f in dataclasses.fields(msg))
    return 0


def _capture(owner: Any) -> list[CapturingPublisher]:
    """Replace every ``pub_*`` publisher of ``owner`` (and its reporter's) by a fake."""
    fakes: list[CapturingPublisher] = []
    for name in list(vars(owner)):
        if name.startswith("pub_") and getattr(owner, name) is not None:
            fake = CapturingPublisher(name)
            setattr(owner, name, fake)
            fakes.append(fake)
    reporter = getattr(owner, "reporter", None)
    if reporter is not None:
        fake = CapturingPublisher("diagnostics")
        reporter._pub = fake
        fakes.append(fake)
    return fakes


@dataclasses.dataclass
class TopicFigures:
    """What one node's handler of one topic did with the fuzzed messages."""

    messages: int = 0
    exceptions: int = 0
    hung: int = 0
    foreign_sent: int = 0
    foreign_counted: int = 0
    bad_commands_sent: int = 0
    bad_commands_counted: int = 0
    first_exception: str = ""
    first_hang: str = ""


@dataclasses.dataclass
class Target:
    """A node under test: its gate counts, fakes, and per topic a valid-message maker and the
    handler; ``judge_commands`` marks the topic whose bad commands the gate must count."""

    name: str
    node: Node
    counts: RejectionCounts
    fakes: list[CapturingPublisher]
    topics: dict[str, tuple[Callable[[], Any], Handler]]
    step: Callable[[], int]
    judge_commands: str = ""
    command_gate_open: Callable[[], bool] = lambda: True


def _date(step: int) -> float:
    """The sim time [s] a generated message of ``step`` carries (steps far ahead wrap round,
    so a stamp stays within builtin_interfaces/Time)."""
    return (step % DATED_STEPS) * PERIOD_S


def _aircraft_msg(rng: np.random.Generator, step: int) -> Any:
    record = dataclasses.replace(fuzzing.aircraft(rng), t_s=_date(step))
    msg = convert.aircraft_state_to_msg(record, step)
    msg.run_id = RUN_ID
    return msg


def _drogue_msg(rng: np.random.Generator, step: int) -> Any:
    record = dataclasses.replace(fuzzing.drogue(rng), t_s=_date(step))
    msg = convert.drogue_state_to_msg(record, step, bool(rng.random() < 0.05))
    msg.run_id = RUN_ID
    return msg


def _command_msg(rng: np.random.Generator, step: int, source: str) -> Any:
    command = CommandRecord(*(rng.normal(size=4) * [0.05, 0.05, 0.05, 0.1] + [0, 0, 0, 0.6]))
    msg = convert.command_to_msg(command, t_s=_date(step), step=step, source=source)
    msg.run_id = RUN_ID
    return msg


def _mode_msg(step: int) -> ModeStatus:
    return ModeStatus(header=convert.header(_date(step)), step=step, run_id=RUN_ID,
                      mode=ModeStatus.MODE_DOCKING, active_controller="ampc", range_m=20.0)


def _switch_command(rng: np.random.Generator, switch: ModeSwitchNode, source: str) -> Any:
    """A command of ``source`` for the mode switch's next step."""
    return _command_msg(rng, switch.outputs.step + 1, source)


def _args(*params: str) -> list[str]:
    out = ["--ros-args", "-p", f"run_id:={RUN_ID}"]
    for p in params:
        out += ["-p", p]
    return out


def _targets(rng: np.random.Generator, scenario_file: str) -> Iterator[Target]:
    """Build the nodes one after the other (each is closed by the caller)."""
    drogue = DrogueNode(_args(f"scenario_file:={scenario_file}"))
    initial_drogue = next(m for _p, m in drogue._initial if hasattr(m, "engaged"))
    initial_drogue.run_id = RUN_ID
    fakes = _capture(drogue)
    yield Target("drogue_node", drogue.node, drogue.gate.counts, fakes, {
        "/receiver/state": (lambda: _aircraft_msg(rng, drogue.outputs.step + 1),
                            drogue._on_receiver),
    }, lambda: drogue.outputs.step + 1)

    sim = SimNode(_args(f"scenario_file:={scenario_file}"))
    fakes = _capture(sim)
    yield Target("sim_node", sim.node, sim.gate.counts, fakes, {
        "/drogue/state": (lambda: copy.deepcopy(initial_drogue), sim._on_drogue),
        "/receiver/actuator_cmd": (lambda: _command_msg(rng, sim.sim.step_index, "ampc"),
                                   sim._on_command),
        "/refuel/mode": (lambda: _mode_msg(sim.sim.step_index), sim._on_mode),
    }, lambda: sim.sim.step_index, judge_commands="/receiver/actuator_cmd",
        command_gate_open=lambda: sim.sim.placed)

    host_node = Node(f"{CONTROLLER}_node", _args())
    host = ControllerHost(host_node, make_controller(CONTROLLER, load_scenario(SCENARIO)),
                          CONTROLLER)
    fakes = _capture(host)
    yield Target("controller_host_pid", host_node, host.gate.counts, fakes, {
        "/receiver/state": (lambda: _aircraft_msg(rng, host.outputs.step + 1),
                            host._on_receiver),
        "/drogue/state": (lambda: _drogue_msg(rng, host.outputs.step + 1), host._on_drogue),
    }, lambda: host.outputs.step + 1)

    switch = ModeSwitchNode(_args())
    fakes = _capture(switch)
    topics: dict[str, tuple[Callable[[], Any], Handler]] = {
        "/receiver/state": (lambda: _aircraft_msg(rng, switch.outputs.step + 1),
                            switch._on_receiver),
        "/drogue/state": (lambda: _drogue_msg(rng, switch.outputs.step + 1), switch._on_drogue),
    }
    for name in switch.expected_controllers:
        topics[f"/{name}/actuator_cmd"] = (
            functools.partial(_switch_command, rng, switch, name),
            functools.partial(switch._on_command, name))
    yield Target("mode_switch_node", switch.node, switch.gate.counts, fakes, topics,
                 lambda: switch.outputs.step + 1)


def _describe(msg: Any) -> str:
    """Step and stamp of a message, for a failure line."""
    stamp = msg.header.stamp
    return f"step {msg.step}, stamp {stamp.sec} s {stamp.nanosec} ns"


def _spoil(msg: Any, rng: np.random.Generator, step: int) -> None:
    """Spoil ``msg`` at random: numbers and headers, run id, step, source."""
    if rng.random() < P_MUTATE_NUMBERS:
        fuzzing.mutate(msg, rng)
    if rng.random() < P_WRONG_RUN:
        msg.run_id = int(rng.choice(FOREIGN_RUN_IDS))
    if rng.random() < P_FAR_STEP:
        if rng.random() < 0.5:
            msg.step = step + int(rng.choice(FAR_AHEAD_STEPS))
        else:
            msg.step = int(rng.integers(0, max(step, 1)))
    if hasattr(msg, "source") and rng.random() < P_WRONG_SOURCE:
        msg.source = str(rng.choice(WRONG_SOURCES))


def _fuzz(target: Target, n: int, rng: np.random.Generator,
          result: SuiteResult) -> dict[str, Any]:
    per_topic = {topic: TopicFigures() for topic in target.topics}
    names = list(target.topics)
    for i in range(n * len(names)):
        topic = names[i % len(names)]
        make, handler = target.topics[topic]
        figures = per_topic[topic]
        msg = make()
        _spoil(msg, rng, target.step())
        foreign = int(msg.run_id) != RUN_ID
        bad_cause: RejectCause | None = None
        if topic == target.judge_commands and not foreign and target.command_gate_open():
            bad_cause = command_problem(convert.command_from_msg(msg)[0])
        before = target.counts.by_cause()
        figures.messages += 1
        try:
            with np.errstate(all="ignore"), _watchdog():
                handler(msg)
        except HandlerHungError:
            figures.hung += 1
            if not figures.first_hang:
                figures.first_hang = _describe(msg)
        except Exception as exc:  # noqa: BLE001 - an escaping exception is the finding
            figures.exceptions += 1
            if not figures.first_exception:
                figures.first_exception = f"{type(exc).__name__}: {exc}"
        after = target.counts.by_cause()
        if foreign:
            figures.foreign_sent += 1
            gained = after[RejectCause.FOREIGN_RUN.value] - before[RejectCause.FOREIGN_RUN.value]
            figures.foreign_counted += gained == 1
        if bad_cause is not None:
            figures.bad_commands_sent += 1
            figures.bad_commands_counted += after[bad_cause.value] - before[bad_cause.value] == 1
    published = {fake.topic: fake.published for fake in target.fakes}
    non_finite = {fake.topic: fake.non_finite for fake in target.fakes}
    for topic, f in per_topic.items():
        where = f"{target.name} {topic}"
        if f.exceptions:
            result.failures.append(f"{where}: {f.exceptions} exceptions escaped "
                                   f"(first: {f.first_exception})")
        if f.hung:
            result.failures.append(f"{where}: {f.hung} messages kept the handler busy past "
                                   f"{HANDLER_LIMIT_S} s (first: {f.first_hang})")
        if f.foreign_counted != f.foreign_sent:
            result.failures.append(f"{where}: {f.foreign_sent - f.foreign_counted} of "
                                   f"{f.foreign_sent} wrong-run messages not counted foreign_run")
        if f.bad_commands_counted != f.bad_commands_sent:
            result.failures.append(
                f"{where}: {f.bad_commands_sent - f.bad_commands_counted} of "
                f"{f.bad_commands_sent} non-finite/implausible commands not counted")
    for topic, count in non_finite.items():
        if count:
            result.failures.append(f"{target.name}: {count} published {topic} messages hold "
                                   "non-finite numbers")
    return {"inputs": {t: dataclasses.asdict(f) for t, f in per_topic.items()},
            "published": published, "published_non_finite": non_finite,
            "gate_counts": target.counts.by_cause(), "final_step": target.step()}


@contextmanager
def _private_domain() -> Iterator[None]:
    """``ROS_DOMAIN_ID`` set to a free private domain for the block (restored after)."""
    old = os.environ.get("ROS_DOMAIN_ID")
    os.environ["ROS_DOMAIN_ID"] = str(pick_domain_id())
    try:
        yield
    finally:
        if old is None:
            del os.environ["ROS_DOMAIN_ID"]
        else:
            os.environ["ROS_DOMAIN_ID"] = old


def run_suite(profile: Profile, seed_base: int, messages: int | None = None) -> SuiteResult:
    """Suite 4 (node callbacks) over ``messages`` per input topic per node."""
    start = time.perf_counter()
    n = MESSAGES[profile] if messages is None else messages
    rng = np.random.default_rng(seed_base + 1)
    result = SuiteResult("fuzzing_node_callbacks")
    figures: dict[str, Any] = {}
    with _private_domain(), tempfile.TemporaryDirectory() as tmp:
        scenario_file = Path(tmp) / "scenario.yaml"
        scenario_file.write_bytes(embedded_scenario_path(SCENARIO).read_bytes())
        for target in _targets(rng, str(scenario_file)):
            try:
                figures[target.name] = _fuzz(target, n, rng, result)
                result.trials += n * len(target.topics)
            finally:
                target.node.close()
    result.figures = {"nodes": figures, "messages_per_topic": n}
    result.wall_time_s = time.perf_counter() - start
    return result.finish()
