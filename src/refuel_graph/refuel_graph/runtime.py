"""The node runtime: ROS 2 style nodes over Cyclone DDS with ROS 2 Jazzy's wire conventions.

A :class:`Node` has publishers, subscriptions and timers, a logger, a clock (``/clock`` sim time
when ``use_sim_time`` is set), parameters declared as a frozen dataclass and read from
``--ros-args --params-file FILE -p name:=value``, topic remapping with ``-r``, and it announces
itself on ``ros_discovery_info`` so that ``ros2 node list`` shows it. Callbacks run on an
:class:`~refuel_graph.executor.Executor`; an exception in a callback, or a sample that fails to
deserialise, is caught, logged (rate-limited) and counted in :attr:`Node.stats`.

Raw CDR access. cyclonedds 11.0.1's public ``DataReader.take`` always deserialises; the runtime
instead calls the binding's C extension ``cyclonedds._clayer.ddspy_take(reader, mask, n)``,
which returns ``[(cdr_bytes, SampleInfo), ...]`` with the bytes exactly as received (CDR
encapsulation header included), and ``ddspy_write(writer, cdr_bytes)`` /
``ddspy_write_ts(writer, cdr_bytes, t_ns)`` to publish pre-serialised bytes. These are private
APIs of that exact version (pinned in pyproject.toml, checked by tests/test_graph_pubsub.py).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import sys
import threading
import time
import weakref
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

from cyclonedds._clayer import ddspy_take, ddspy_write, ddspy_write_ts
from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from refuel_core.params import ParameterError, load_params, parse_override, read_params_file
from refuel_msgs_py import (
    MessageError,
    dds_topic_name,
    deserialize,
    get_class,
    normalize_type,
    ns_from_time_msg,
    ros_type_of,
    serialize,
    type_hash,
)

from refuel_graph import qos as qos_mod
from refuel_graph.arguments import RosArgs, parse_ros_args
from refuel_graph.clock import Clock, ClockType
from refuel_graph.context import Context, default_context, delete_entity
from refuel_graph.graph import GraphSnapshot, gid_of_guid
from refuel_graph.log import RateLimiter, get_logger, ros_logger_name
from refuel_graph.names import fully_qualified_node_name, validate_node_name

if TYPE_CHECKING:
    import logging

T = TypeVar("T")


class NodeHost(Protocol):
    """What a node needs of the executors spinning it (:class:`refuel_graph.executor.Executor`
    is one); a protocol, so this module does not import the executor that imports it."""

    def wake(self) -> None: ...

    def remove_node(self, node: Node) -> None: ...

#: Name of the parameter that switches a node to /clock time (ROS 2 convention).
USE_SIM_TIME = "use_sim_time"
#: Node-level parameter: the identity of the launch a node belongs to (see :attr:`Node.run_id`).
RUN_ID = "run_id"
#: Exit status of a node process that stopped itself because it could not go on (Node.fail).
NODE_FAILURE_EXIT_CODE = 1
#: Largest run identity: refuel_msgs carry it as uint64; YAML and -p take it as a signed int.
MAX_RUN_ID = 2**63 - 1
CLOCK_TOPIC = "/clock"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"

#: Sample/view/instance state mask that takes every sample a reader holds.
_ANY_STATE = SampleState.Any | ViewState.Any | InstanceState.Any
#: CDR payloads travel padded to a multiple of 4 bytes (the binding's DataWriter.write does the
#: same; DDS-XTypes 1.3 §7.6.3.1.2 lets the options field announce up to 3 padding bytes).
_CDR_ALIGN = 4
_CDR_HEADER_SIZE = 4
#: Index of the low byte of the (big-endian) encapsulation options field.
_CDR_OPTIONS_LO = 3
#: Minimum interval between two log lines about the same failing callback or topic, seconds.
ERROR_LOG_PERIOD_S = 1.0
#: Poll period of the graph wait helpers, seconds (discovery runs on Cyclone's threads).
GRAPH_POLL_S = 0.02

MsgType = type[Any] | str
QosLike = qos_mod.QosProfile | int | str


@dataclass(frozen=True, slots=True)
class RawSample:
    """A sample as received: CDR bytes (with encapsulation header) and timestamps.

    ``source_timestamp_ns``: the writer's source timestamp (UNIX epoch ns, wall clock of the
    writer); ``received_ns``: this process's wall clock when the sample was taken.
    """

    data: bytes
    ros_type: str
    topic: str
    source_timestamp_ns: int
    received_ns: int


@dataclass
class NodeStats:
    """Counters of a node (read them; the runtime increments them)."""

    messages_published: int = 0
    messages_received: int = 0
    callback_errors: int = 0
    deserialise_errors: int = 0
    timer_fires: int = 0


def _resolve_type(msg_type: MsgType) -> tuple[str, type[Any]]:
    if isinstance(msg_type, str):
        ros_type = normalize_type(msg_type)
        return ros_type, get_class(ros_type)
    return ros_type_of(msg_type), msg_type


def as_qos_profile(qos: QosLike) -> qos_mod.QosProfile:
    """A QosProfile from a profile, a keep-last depth (default profile) or a profile name."""
    if isinstance(qos, qos_mod.QosProfile):
        return qos
    if isinstance(qos, bool):
        raise TypeError("qos must be a QosProfile, a depth or a profile name, not a bool")
    if isinstance(qos, int):
        return qos_mod.DEFAULT.with_depth(qos)
    if isinstance(qos, str):
        return qos_mod.profile(qos)
    raise TypeError(f"qos must be a QosProfile, a depth or a profile name, got {qos!r}")


def _pad(data: bytes) -> bytes:
    """``data`` padded with zeros to a multiple of 4 bytes, the padding announced in the two
    low bits of the encapsulation options (DDS-XTypes 1.3, §7.6.3.1.2)."""
    rem = len(data) % _CDR_ALIGN
    if rem == 0:
        return data
    pad = _CDR_ALIGN - rem
    options_lo = data[_CDR_OPTIONS_LO] | pad
    return (
        data[:_CDR_OPTIONS_LO] + bytes((options_lo,)) + data[_CDR_OPTIONS_LO + 1 :] + b"\0" * pad
    )


class Publisher:
    """A DDS writer on a ROS topic. Create with :meth:`Node.create_publisher`."""

    def __init__(
        self, node: Node, ros_type: str, cls: type[Any], topic: str, qos: qos_mod.QosProfile
    ) -> None:
        self.node = node
        self.ros_type = ros_type
        self.msg_class = cls
        self.topic = topic
        self.qos = qos
        dds_topic = node.context.topic(dds_topic_name(topic), cls)
        self._writer: DataWriter[Any] | None = DataWriter(
            node.context.participant, dds_topic, qos=qos.to_dds(type_hash(ros_type))
        )
        self._ref = self._writer._ref
        self.gid = gid_of_guid(self._writer.guid)

    @property
    def closed(self) -> bool:
        """Whether the publisher was destroyed."""
        return self._writer is None

    def publish(self, msg: Any, *, source_timestamp_ns: int | None = None) -> None:
        """Serialise and send ``msg``.

        Raises:
            TypeError: ``msg`` is not of this publisher's type.
            MessageError: a field does not fit its type, or DDS refused the sample.
        """
        if not isinstance(msg, self.msg_class):
            raise TypeError(
                f"publisher on {self.topic} sends {self.ros_type}, got {type(msg).__name__}"
            )
        self._write(serialize(msg), source_timestamp_ns)

    def publish_raw(self, data: bytes, *, source_timestamp_ns: int | None = None) -> None:
        """Send pre-serialised CDR bytes (with the 4-byte encapsulation header) unchanged.

        Cyclone checks the bytes against the type before sending (a truncated sample is refused
        with MessageError); contents it does not check (e.g. UTF-8 in strings) reach readers as
        they are, which is what replaying a recording needs.
        """
        if not isinstance(data, bytes | bytearray | memoryview):
            raise TypeError(f"publish_raw needs bytes, got {type(data).__name__}")
        raw = bytes(data)
        if len(raw) < _CDR_HEADER_SIZE:
            raise MessageError(f"{self.topic}: {len(raw)} bytes is shorter than a CDR header")
        self._write(raw, source_timestamp_ns)

    def _write(self, data: bytes, source_timestamp_ns: int | None) -> None:
        if self._writer is None:
            raise RuntimeError(f"publisher on {self.topic} is closed")
        payload = _pad(data)
        if source_timestamp_ns is None:
            ret = ddspy_write(self._ref, payload)
        else:
            ret = ddspy_write_ts(self._ref, payload, int(source_timestamp_ns))
        if ret < 0:
            raise MessageError(
                f"DDS refused a {len(payload)}-byte {self.ros_type} sample on {self.topic} "
                f"(return code {ret}): not valid CDR for this type"
            )
        self.node.stats.messages_published += 1

    def matched_count(self) -> int:
        """Number of subscriptions currently matched (QoS-compatible) with this publisher."""
        if self._writer is None:
            return 0
        return int(self._writer.get_publication_matched_status().current_count)

    def wait_for_matched(self, count: int = 1, timeout_s: float = 10.0) -> bool:
        """Block until at least ``count`` subscriptions matched; False on timeout."""
        return _poll_until(lambda: self.matched_count() >= count, timeout_s)

    def close(self) -> None:
        """Destroy the DDS writer; idempotent."""
        writer, self._writer = self._writer, None
        if writer is not None:
            delete_entity(writer)
            self.node._endpoint_closed(self)


class Subscription:
    """A DDS reader on a ROS topic. Create with :meth:`Node.create_subscription`."""

    def __init__(
        self,
        node: Node,
        ros_type: str,
        cls: type[Any],
        topic: str,
        callback: Callable[[Any], None],
        qos: qos_mod.QosProfile,
        raw: bool,
    ) -> None:
        self.node = node
        self.ros_type = ros_type
        self.msg_class = cls
        self.topic = topic
        self.qos = qos
        self.raw = raw
        self._callback = callback
        dds_topic = node.context.topic(dds_topic_name(topic), cls)
        self._reader: DataReader[Any] | None = DataReader(
            node.context.participant, dds_topic, qos=qos.to_dds(type_hash(ros_type))
        )
        self._ref = self._reader._ref
        self.condition: ReadCondition | None = ReadCondition(self._reader, _ANY_STATE)
        self.gid = gid_of_guid(self._reader.guid)

    @property
    def closed(self) -> bool:
        """Whether the subscription was destroyed."""
        return self._reader is None

    def matched_count(self) -> int:
        """Number of publishers currently matched (QoS-compatible) with this subscription."""
        if self._reader is None:
            return 0
        return int(self._reader.get_subscription_matched_status().current_count)

    def wait_for_matched(self, count: int = 1, timeout_s: float = 10.0) -> bool:
        """Block until at least ``count`` publishers matched; False on timeout."""
        return _poll_until(lambda: self.matched_count() >= count, timeout_s)

    def take_and_dispatch(self, max_samples: int) -> int:
        """Take up to ``max_samples`` samples and run the callback on each; returns how many.

        Called by the executor. Never raises for bad data or a failing callback: those are
        counted in the node's stats and logged (rate-limited).
        """
        if self._reader is None:
            return 0
        taken = ddspy_take(self._ref, _ANY_STATE, max_samples)
        if isinstance(taken, int):
            if self._reader is not None:
                self.node._report("take", self.topic, RuntimeError(f"dds take returned {taken}"))
            return 0
        count = 0
        received_ns = time.time_ns()
        stats = self.node.stats
        for data, info in taken:
            if not info.valid_data:
                continue
            count += 1
            stats.messages_received += 1
            arg: Any
            if self.raw:
                arg = RawSample(data, self.ros_type, self.topic, info.source_timestamp, received_ns)
            else:
                try:
                    arg = deserialize(self.ros_type, data)
                except Exception as exc:  # any decoder failure is the sender's fault, not ours
                    stats.deserialise_errors += 1
                    self.node._report("deserialise", self.topic, exc)
                    continue
            try:
                self._callback(arg)
            except Exception as exc:  # a callback must never take the node down
                stats.callback_errors += 1
                self.node._report("callback", self.topic, exc)
        return count

    def close(self) -> None:
        """Destroy the DDS reader; idempotent."""
        reader, self._reader = self._reader, None
        if reader is not None:
            condition, self.condition = self.condition, None
            delete_entity(condition)
            delete_entity(reader)
            self.node._endpoint_closed(self)


class Timer:
    """A periodic callback on the node's clock. Create with :meth:`Node.create_timer`.

    Like rcl's timers: after a late or skipped period (or a jump of sim time) the callback runs
    once and the next deadline is the next multiple of the period after now. A sim-time timer
    fires when ``/clock`` reaches its deadline; it never fires before the first ``/clock`` sample.
    A backward jump of sim time restarts the timer from the new time.
    """

    def __init__(self, node: Node, period_s: float, callback: Callable[[], None]) -> None:
        if isinstance(period_s, bool) or not isinstance(period_s, int | float):
            raise TypeError(f"timer period must be a number of seconds, got {period_s!r}")
        if not math.isfinite(period_s) or period_s <= 0.0:
            raise ValueError(f"timer period must be finite and > 0 s, got {period_s}")
        self.node = node
        self.period_s = float(period_s)
        self.period_ns = max(1, round(period_s * 1e9))
        self._callback = callback
        self._clock = node.get_clock()
        self.sim_time = self._clock.use_sim_time
        self._canceled = False
        self._next_ns = self._now_ns() + self.period_ns

    def _now_ns(self) -> int:
        return self._clock.now_ns() if self.sim_time else time.monotonic_ns()

    @property
    def is_canceled(self) -> bool:
        """Whether :meth:`cancel` was called (or the node closed)."""
        return self._canceled

    def cancel(self) -> None:
        """Stop the timer."""
        self._canceled = True

    def reset(self) -> None:
        """Restart: the next call is one period from now."""
        self._canceled = False
        self._next_ns = self._now_ns() + self.period_ns

    def time_until_due_ns(self) -> int | None:
        """Nanoseconds of wall time until due (0 if due); None for sim-time or canceled timers."""
        if self._canceled or self.sim_time:
            return None
        return max(0, self._next_ns - time.monotonic_ns())

    def is_due(self) -> bool:
        """Whether the callback should run now."""
        if self._canceled:
            return False
        if self.sim_time and not self._clock.sim_time_received:
            return False
        return self._now_ns() >= self._next_ns

    def fire(self) -> None:
        """Run the callback (errors counted and logged) and schedule the next deadline."""
        now = self._now_ns()
        self._next_ns += self.period_ns
        if self._next_ns <= now:
            missed = (now - self._next_ns) // self.period_ns + 1
            self._next_ns += missed * self.period_ns
        self.node.stats.timer_fires += 1
        try:
            self._callback()
        except Exception as exc:  # a callback must never take the node down
            self.node.stats.callback_errors += 1
            self.node._report("timer", f"{self.period_s} s timer", exc)

    def _on_time_jump(self, _old_ns: int, new_ns: int) -> None:
        if self.sim_time:
            self._next_ns = new_ns + self.period_ns


def _poll_until(predicate: Callable[[], bool], timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while True:
        if predicate():
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(GRAPH_POLL_S)


class Node:
    """A ROS 2 style node. A context manager; :meth:`close` is idempotent.

    Args:
        name: node name in code (``-r __node:=other`` renames it).
        argv: command-line arguments without the program name; ``None`` reads ``sys.argv[1:]``.
            Only the ``--ros-args`` part is used (see :mod:`refuel_graph.arguments`);
            :attr:`unparsed_args` holds the rest.
        namespace: default namespace (``-r __ns:=/ns`` overrides it).
        domain_id: DDS domain; ``None`` reads ``ROS_DOMAIN_ID`` (default 0).
        use_sim_time: force sim time on/off; ``None`` reads the ``use_sim_time`` parameter
            (bool, default False) from the params files and ``-p`` overrides.
        context: share an explicit :class:`~refuel_graph.context.Context` (default: the process's
            context for the domain, closed with its last node).

    Raises:
        ArgumentError: malformed ``--ros-args``.
        ParameterError: unreadable/malformed params file, or a bad ``use_sim_time``.
        InvalidNameError: invalid node name or namespace.
    """

    def __init__(
        self,
        name: str,
        argv: Sequence[str] | None = None,
        *,
        namespace: str = "",
        domain_id: int | None = None,
        use_sim_time: bool | None = None,
        context: Context | None = None,
    ) -> None:
        self._closed = True  # until fully constructed, close() has nothing to undo
        args = list(sys.argv[1:] if argv is None else argv)
        self.ros_args: RosArgs = parse_ros_args(args)
        self.unparsed_args: list[str] = list(self.ros_args.unparsed)
        self._code_name = validate_node_name(name)
        self._name = self.ros_args.node_name(name)
        self._match_names = tuple(dict.fromkeys((self._code_name, self._name)))
        self._namespace = self.ros_args.namespace(namespace, self._match_names)
        self._fqn = fully_qualified_node_name(self._name, self._namespace)
        logger_name = ros_logger_name(self._name, self._namespace)
        self._logger = get_logger(logger_name, self.ros_args.log_level_for(logger_name))
        self._param_values, self._overrides, file_sim_time, run_id = (
            self._read_parameter_sources()
        )
        #: Identity of the launch this node belongs to (``-p run_id:=N``; 0 outside a launch).
        #: Every refuel message the node publishes carries it, and lockstep inputs of any other
        #: run are rejected (refuel_graph.lockstep.InputGate), so two graphs on one domain never
        #: act on each other's messages.
        self.run_id: int = run_id
        #: Exit status the node's process ends with (:meth:`fail` sets it).
        self.exit_code = 0
        sim = file_sim_time if use_sim_time is None else bool(use_sim_time)
        self._clock = Clock(ClockType.SIM_TIME if sim else ClockType.SYSTEM_TIME)
        self.stats = NodeStats()
        self._limiter = RateLimiter(ERROR_LOG_PERIOD_S)
        self._lock = threading.RLock()
        self._publishers: list[Publisher] = []
        self._subscriptions: list[Subscription] = []
        self._timers: list[Timer] = []
        self._shutdown_callbacks: list[Callable[[], None]] = []
        self._executors: weakref.WeakSet[NodeHost] = weakref.WeakSet()
        self.version = 0
        self.parameters: Any = None
        self._owns_context = context is None
        self.context = context if context is not None else default_context(domain_id)
        self._closed = False
        self.context.add_node(self)
        self.clock_subscription: Subscription | None = None
        if sim:
            self.clock_subscription = self.create_subscription(
                CLOCK_TYPE, CLOCK_TOPIC, self._on_clock, qos_mod.CLOCK
            )

    # ---------------------------------------------------------------------- identity

    @property
    def name(self) -> str:
        """Node name (after remapping)."""
        return self._name

    @property
    def namespace(self) -> str:
        """Absolute namespace (``/`` for the root)."""
        return self._namespace

    @property
    def fully_qualified_name(self) -> str:
        """``/ns/name``."""
        return self._fqn

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has run."""
        return self._closed

    def entity_gids(self) -> tuple[list[bytes], list[bytes]]:
        """(reader GIDs, writer GIDs) of this node's endpoints, for ros_discovery_info."""
        with self._lock:
            return [s.gid for s in self._subscriptions], [p.gid for p in self._publishers]

    def get_logger(self) -> logging.Logger:
        """The node's logger (``[LEVEL] [time] [node]: ...`` on stderr)."""
        return self._logger

    # ------------------------------------------------------------------------ parameters

    def _param_key(self) -> str:
        return self._name if self._namespace == "/" else self._fqn.lstrip("/")

    def _read_parameter_sources(self) -> tuple[dict[str, Any], list[str], bool, int]:
        merged: dict[str, Any] = {}
        for path in self.ros_args.params_files:
            values = read_params_file(path, self._param_key())
            _deep_merge(merged, values)
        overrides = self.ros_args.overrides_for(self._match_names)
        sim: Any = merged.get(USE_SIM_TIME, False)
        run_id: Any = merged.get(RUN_ID, 0)
        for text in overrides:
            key, value = parse_override(text)
            if key == USE_SIM_TIME:
                sim = value
            elif key == RUN_ID:
                run_id = value
        if not isinstance(sim, bool):
            raise ParameterError(USE_SIM_TIME, f"expected true/false, got {sim!r}")
        if isinstance(run_id, bool) or not isinstance(run_id, int) or not 0 <= run_id <= MAX_RUN_ID:
            raise ParameterError(RUN_ID, f"expected an integer in 0..{MAX_RUN_ID}, got {run_id!r}")
        return merged, overrides, sim, run_id

    def declare_parameters(self, cls: type[T]) -> T:
        """Build the frozen parameter dataclass ``cls`` for this node and keep it as
        :attr:`parameters`.

        Sources, later winning: the dataclass defaults, the node's sections (``/**``, then its
        name) of each ``--params-file`` in order, then ``-p name:=value``. ``use_sim_time`` and
        ``run_id`` (node-level, see :attr:`run_id`) are taken out unless ``cls`` declares them.

        Raises:
            ParameterError: naming the parameter at fault (unknown name, wrong type, out of
                range, a failed ``__post_init__`` check); :func:`refuel_graph.executor.run`
                turns it into exit code 2.
        """
        declared = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        values = copy.deepcopy(self._param_values)
        overrides = list(self._overrides)
        for reserved in (USE_SIM_TIME, RUN_ID):
            if reserved not in declared:
                values.pop(reserved, None)
                overrides = [o for o in overrides if parse_override(o)[0] != reserved]
        try:
            params = load_params(cls, self._param_key(), values=values, overrides=overrides)
        except ParameterError as exc:
            raise ParameterError(exc.name, f"{exc.problem} (node {self._fqn})") from exc
        self.parameters = params
        return params

    # ----------------------------------------------------------------------- endpoints

    def resolve_topic_name(self, topic: str) -> str:
        """Fully qualified name of ``topic`` for this node, after remapping."""
        return self.ros_args.remap_topic(topic, self._name, self._namespace, self._match_names)

    def create_publisher(
        self, msg_type: MsgType, topic: str, qos: QosLike = qos_mod.DEFAULT
    ) -> Publisher:
        """A publisher of ``msg_type`` (a message class or ``"pkg/msg/Name"``) on ``topic``.

        ``topic`` is relative to the namespace unless absolute, and remapped by ``-r``.
        """
        ros_type, cls = _resolve_type(msg_type)
        profile = as_qos_profile(qos)
        with self._lock:
            self._check_open()
            pub = Publisher(self, ros_type, cls, self.resolve_topic_name(topic), profile)
            self._publishers.append(pub)
            self._changed()
        return pub

    def create_subscription(
        self,
        msg_type: MsgType,
        topic: str,
        callback: Callable[[Any], None],
        qos: QosLike = qos_mod.DEFAULT,
        *,
        raw: bool = False,
    ) -> Subscription:
        """A subscription; ``callback(msg)`` runs on the executor for every sample.

        With ``raw=True`` the callback gets a :class:`RawSample` of the CDR bytes as received
        (no deserialisation), e.g. for recording.
        """
        ros_type, cls = _resolve_type(msg_type)
        profile = as_qos_profile(qos)
        if not callable(callback):
            raise TypeError("subscription callback must be callable")
        with self._lock:
            self._check_open()
            sub = Subscription(
                self, ros_type, cls, self.resolve_topic_name(topic), callback, profile, raw
            )
            self._subscriptions.append(sub)
            self._changed()
        return sub

    def create_timer(self, period_s: float, callback: Callable[[], None]) -> Timer:
        """A timer calling ``callback()`` every ``period_s`` seconds of the node's clock."""
        if not callable(callback):
            raise TypeError("timer callback must be callable")
        with self._lock:
            self._check_open()
            timer = Timer(self, period_s, callback)
            self._clock.on_time_jump(timer._on_time_jump)
            self._timers.append(timer)
            self.version += 1
        self._wake_executors()
        return timer

    def destroy_timer(self, timer: Timer) -> None:
        """Cancel and forget ``timer``."""
        timer.cancel()
        with self._lock:
            if timer in self._timers:
                self._timers.remove(timer)
                self.version += 1

    @property
    def publishers(self) -> tuple[Publisher, ...]:
        """Open publishers."""
        with self._lock:
            return tuple(self._publishers)

    @property
    def subscriptions(self) -> tuple[Subscription, ...]:
        """Open subscriptions (the internal /clock one included)."""
        with self._lock:
            return tuple(self._subscriptions)

    @property
    def timers(self) -> tuple[Timer, ...]:
        """Timers."""
        with self._lock:
            return tuple(self._timers)

    def _endpoint_closed(self, endpoint: Publisher | Subscription) -> None:
        with self._lock:
            if isinstance(endpoint, Publisher) and endpoint in self._publishers:
                self._publishers.remove(endpoint)
            elif isinstance(endpoint, Subscription) and endpoint in self._subscriptions:
                self._subscriptions.remove(endpoint)
            else:
                return
            if not self._closed:
                self._changed()

    def _changed(self) -> None:
        self.version += 1
        self.context.nodes_changed()
        self._wake_executors()

    def _wake_executors(self) -> None:
        for ex in list(self._executors):
            ex.wake()

    # ---------------------------------------------------------------------------- time

    def get_clock(self) -> Clock:
        """The node's clock (system time, or /clock sim time with ``use_sim_time``)."""
        return self._clock

    @property
    def use_sim_time(self) -> bool:
        """Whether this node follows /clock."""
        return self._clock.use_sim_time

    def now_ns(self) -> int:
        """Current time of the node's clock, integer ns."""
        return self._clock.now_ns()

    def now_s(self) -> float:
        """Current time of the node's clock, seconds."""
        return self._clock.now_s()

    def _on_clock(self, msg: Any) -> None:
        self._clock.set_sim_time_ns(ns_from_time_msg(msg.clock))

    # --------------------------------------------------------------------------- graph

    def graph(self) -> GraphSnapshot:
        """Snapshot of the discovered ROS graph (topics, endpoints with QoS/type hash, nodes)."""
        return self.context.graph()

    def wait_for_graph(self, predicate: Callable[[GraphSnapshot], bool], timeout_s: float) -> bool:
        """Poll :meth:`graph` until ``predicate(snapshot)``; False on timeout.

        Blocks the calling thread; callbacks do not run meanwhile unless another thread spins.
        """
        return _poll_until(lambda: predicate(self.graph()), timeout_s)

    def wait_for_topics(
        self,
        topics: Iterable[str],
        timeout_s: float,
        *,
        publishers: int = 1,
        subscriptions: int = 0,
    ) -> bool:
        """Wait until every topic (resolved like this node's topics) has at least ``publishers``
        publishers and ``subscriptions`` subscriptions in the graph."""
        names = [self.resolve_topic_name(t) for t in topics]

        def ready(g: GraphSnapshot) -> bool:
            return all(
                len(g.publishers(n)) >= publishers and len(g.subscriptions(n)) >= subscriptions
                for n in names
            )

        return self.wait_for_graph(ready, timeout_s)

    def wait_for_nodes(self, names: Iterable[str], timeout_s: float) -> bool:
        """Wait until every fully qualified node name (``/ns/name``) is in the graph."""
        wanted = set(names)
        return self.wait_for_graph(lambda g: wanted <= set(g.node_names()), timeout_s)

    # ------------------------------------------------------------------------ errors

    def _report(self, kind: str, where: str, exc: BaseException) -> None:
        key = f"{kind}:{where}"
        allowed, suppressed = self._limiter.allow(key)
        if not allowed:
            return
        more = f" ({suppressed} more since the last report)" if suppressed else ""
        first = self.stats.callback_errors + self.stats.deserialise_errors <= 1
        self._logger.error(
            "%s error on %s: %s: %s%s",
            kind,
            where,
            type(exc).__name__,
            exc,
            more,
            exc_info=exc if first and kind != "deserialise" else None,
        )

    # ------------------------------------------------------------------------- close

    def add_shutdown_callback(self, callback: Callable[[], None]) -> None:
        """Run ``callback()`` at :meth:`close`, before the endpoints go (e.g. flush a file)."""
        with self._lock:
            self._shutdown_callbacks.append(callback)

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError(f"node {self._fqn} is closed")

    def fail(self, message: str) -> None:
        """Stop the node because it cannot go on (its process then exits with
        :data:`NODE_FAILURE_EXIT_CODE`); for a node that must not publish what it has."""
        self._logger.error("%s; stopping", message)
        self.exit_code = NODE_FAILURE_EXIT_CODE
        self.close()

    def close(self) -> None:
        """Run shutdown callbacks, destroy timers and endpoints, leave the graph; idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            callbacks, self._shutdown_callbacks = self._shutdown_callbacks, []
        for cb in callbacks:
            try:
                cb()
            except Exception as exc:  # one failing hook must not stop the others
                self._logger.error("shutdown callback failed: %s: %s", type(exc).__name__, exc)
        for ex in list(self._executors):
            ex.remove_node(self)
        with self._lock:
            for timer in self._timers:
                timer.cancel()
            self._timers.clear()
            endpoints: list[Publisher | Subscription] = [*self._subscriptions, *self._publishers]
        for ep in endpoints:
            ep.close()
        last = self.context.remove_node(self)
        if last and self._owns_context:
            self.context.close()

    def __enter__(self) -> Node:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Node({self._fqn!r}, domain={self.context.domain_id})"


def _deep_merge(into: dict[str, Any], new: dict[str, Any]) -> None:
    for key, value in new.items():
        if isinstance(value, dict) and isinstance(into.get(key), dict):
            _deep_merge(into[key], value)
        else:
            into[key] = copy.deepcopy(value)


def wait_for_matched(
    endpoints: Iterable[Publisher | Subscription], timeout_s: float, count: int = 1
) -> bool:
    """Wait until every publisher/subscription has at least ``count`` matched peers."""
    eps = list(endpoints)
    return _poll_until(lambda: all(e.matched_count() >= count for e in eps), timeout_s)
