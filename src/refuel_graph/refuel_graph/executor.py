"""Single-threaded executor for one or several nodes, and the standard node ``main``.

One thread runs every callback of the executor's nodes, in a fixed order per iteration, so a run
is deterministic for a given arrival order of samples:

1. the nodes' internal ``/clock`` subscriptions (sim time moves first),
2. the timers that are due (wall timers on the monotonic clock, sim timers on /clock),
3. every other subscription, in node order then creation order, up to ``batch_size`` samples
   each (as rclcpp's executor handles timers before subscriptions).

It sleeps in a Cyclone DDS WaitSet on one ReadCondition per subscription plus a GuardCondition
(woken by :meth:`Executor.wake` / :meth:`Executor.shutdown` and by endpoint changes), with a
timeout set by the next wall-timer deadline and capped at :data:`MAX_WAIT_S` so that Python
signal handlers run promptly (they only run between bytecodes, not inside the C wait).

:meth:`Executor.spin` installs SIGINT and SIGTERM handlers (main thread only) that stop spinning;
:func:`run` then closes the nodes (running their shutdown callbacks, e.g. a recorder's flush) and
returns exit code 0.
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from types import FrameType
from typing import Any

from cyclonedds.core import DDSException, GuardCondition, WaitSet
from refuel_core.params import PARAMETER_ERROR_EXIT_CODE, ParameterError

from refuel_graph.arguments import ArgumentError
from refuel_graph.context import delete_entity
from refuel_graph.context import shutdown as shutdown_context
from refuel_graph.log import get_logger
from refuel_graph.names import InvalidNameError
from refuel_graph.runtime import Node, Subscription, Timer

#: Longest single wait, seconds: bounds the delay before a SIGINT/SIGTERM handler runs.
MAX_WAIT_S = 0.05
#: Samples taken from one subscription per iteration (keeps topics fair under load).
DEFAULT_BATCH = 64
NS_PER_S = 1_000_000_000

#: Exit status of a node stopped cleanly (also after SIGINT/SIGTERM).
EXIT_OK = 0

_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Executor:
    """Spins nodes in the calling thread. A context manager; :meth:`close` is idempotent."""

    def __init__(
        self, nodes: Node | Iterable[Node] = (), *, batch_size: int = DEFAULT_BATCH
    ) -> None:
        if batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {batch_size}")
        self.batch_size = batch_size
        self._nodes: list[Node] = []
        self._lock = threading.RLock()
        self._waitset: WaitSet | None = None
        self._guard: GuardCondition | None = None
        self._participant: Any = None
        self._attached: dict[int, Subscription] = {}
        self._versions: dict[int, int] = {}
        self._clock_subs: list[Subscription] = []
        self._subs: list[Subscription] = []
        self._timers: list[Timer] = []
        self._stop = threading.Event()
        self.stop_signal: int | None = None
        self._closed = False
        for node in [nodes] if isinstance(nodes, Node) else list(nodes):
            self.add_node(node)

    # ------------------------------------------------------------------------- nodes

    @property
    def nodes(self) -> tuple[Node, ...]:
        """The nodes this executor spins."""
        with self._lock:
            return tuple(self._nodes)

    def add_node(self, node: Node) -> None:
        """Spin ``node`` too (all nodes of one executor must share a DDS context)."""
        with self._lock:
            if self._closed:
                raise RuntimeError("executor is closed")
            if node.closed:
                raise ValueError(f"{node!r} is closed")
            if node in self._nodes:
                return
            participant = node.context.participant
            if self._participant is None:
                self._participant = participant
                self._waitset = WaitSet(participant)
                self._guard = GuardCondition(participant)
                self._waitset.attach(self._guard)
            elif participant is not self._participant:
                raise ValueError("all nodes of an executor must share one DDS context (domain)")
            self._nodes.append(node)
            node._executors.add(self)
            self._versions.pop(id(node), None)
        self.wake()

    def remove_node(self, node: Node) -> None:
        """Stop spinning ``node`` (it stays open)."""
        with self._lock:
            if node in self._nodes:
                self._nodes.remove(node)
                node._executors.discard(self)
                self._versions.pop(id(node), None)
                self._versions[-1] = -1  # force a resync
        self.wake()

    def wake(self) -> None:
        """Interrupt the current wait (thread-safe)."""
        guard = self._guard
        if guard is not None and not self._closed:
            try:
                guard.set(True)
            except DDSException:
                pass  # the context is closing; the wait ends by itself

    def _sync(self) -> None:
        """Refresh the subscription/timer lists and the WaitSet when a node changed."""
        with self._lock:
            current = {id(n): n.version for n in self._nodes}
            if current == self._versions:
                return
            self._versions = current
            clock_subs: list[Subscription] = []
            subs: list[Subscription] = []
            timers: list[Timer] = []
            for node in self._nodes:
                for sub in node.subscriptions:
                    (clock_subs if sub is node.clock_subscription else subs).append(sub)
                timers.extend(node.timers)
            wanted = {id(s): s for s in clock_subs + subs if s.condition is not None}
            waitset = self._waitset
            if waitset is not None:
                for key in [k for k in self._attached if k not in wanted]:
                    cond = self._attached.pop(key).condition
                    if cond is not None:
                        waitset.detach(cond)
                for key, sub in wanted.items():
                    if key not in self._attached and sub.condition is not None:
                        waitset.attach(sub.condition)
                        self._attached[key] = sub
                self._prune_deleted()
            self._clock_subs, self._subs, self._timers = clock_subs, subs, timers

    def _prune_deleted(self) -> None:
        """Forget conditions whose readers were deleted (their handles are gone in C)."""
        waitset = self._waitset
        if waitset is None:
            return
        live = {id(s.condition) for s in self._attached.values() if s.condition is not None}
        live.add(id(self._guard))
        waitset.attached = [a for a in waitset.attached if id(a[0]) in live]

    # ------------------------------------------------------------------------ spinning

    def _wait_timeout_ns(self, timeout_s: float | None) -> int:
        limit_ns = round(MAX_WAIT_S * NS_PER_S)
        if timeout_s is not None:
            limit_ns = min(limit_ns, max(0, round(timeout_s * NS_PER_S)))
        for timer in self._timers:
            due = timer.time_until_due_ns()
            if due is not None:
                limit_ns = min(limit_ns, due)
            elif timer.is_due():
                return 0
        return limit_ns

    def _dispatch(self) -> int:
        count = 0
        for sub in self._clock_subs:
            count += sub.take_and_dispatch(self.batch_size)
        for timer in self._timers:
            if timer.is_due():
                timer.fire()
                count += 1
        for sub in self._subs:
            count += sub.take_and_dispatch(self.batch_size)
        return count

    def spin_once(self, timeout_s: float | None = None) -> int:
        """Wait up to ``timeout_s`` (None: until work arrives or :meth:`shutdown`) and run what is
        ready; returns the number of callbacks run."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            self._sync()
            remaining = None if deadline is None else max(0.0, deadline - time.monotonic())
            wait_ns = self._wait_timeout_ns(remaining)
            waitset, guard = self._waitset, self._guard
            if waitset is None or guard is None:
                time.sleep(wait_ns / NS_PER_S)
            else:
                try:
                    waitset.wait(wait_ns)
                    guard.set(False)
                except DDSException:
                    # The nodes' context was closed under us (e.g. by another thread).
                    if all(n.closed for n in self.nodes):
                        return 0
                    raise
            count = self._dispatch()
            if count or self._stop.is_set():
                return count
            if deadline is not None and time.monotonic() >= deadline:
                return 0

    def spin_until(self, predicate: Callable[[], bool], timeout_s: float | None = None) -> bool:
        """Spin until ``predicate()`` is true (True), or timeout / shutdown (False)."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while not self._stop.is_set():
            if predicate():
                return True
            remaining = None if deadline is None else deadline - time.monotonic()
            if remaining is not None and remaining <= 0.0:
                return False
            self.spin_once(MAX_WAIT_S if remaining is None else min(MAX_WAIT_S, remaining))
        return bool(predicate())

    def spin(
        self, nodes: Node | Iterable[Node] | None = None, *, handle_signals: bool = True
    ) -> None:
        """Spin until :meth:`shutdown`, SIGINT or SIGTERM (then :attr:`stop_signal` is set) or
        until every node closed."""
        if nodes is not None:
            for node in [nodes] if isinstance(nodes, Node) else list(nodes):
                self.add_node(node)
        restore = self._install_signal_handlers() if handle_signals else {}
        try:
            while not self._stop.is_set():
                with self._lock:
                    if not self._nodes:
                        break
                self.spin_once(MAX_WAIT_S)
        finally:
            for sig, handler in restore.items():
                signal.signal(sig, handler)

    def _install_signal_handlers(self) -> dict[int, Any]:
        if threading.current_thread() is not threading.main_thread():
            return {}
        previous: dict[int, Any] = {}

        def on_signal(signum: int, _frame: FrameType | None) -> None:
            if self.stop_signal is None:
                self.stop_signal = signum
            self.shutdown()

        for sig in _STOP_SIGNALS:
            previous[sig] = signal.signal(sig, on_signal)
        return previous

    def shutdown(self) -> None:
        """Ask :meth:`spin` to return (thread-safe, signal-safe)."""
        self._stop.set()
        self.wake()

    @property
    def stopping(self) -> bool:
        """Whether :meth:`shutdown` was requested."""
        return self._stop.is_set()

    def close(self) -> None:
        """Detach from the nodes (they stay open) and free the WaitSet; idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            for node in self._nodes:
                node._executors.discard(self)
            self._nodes.clear()
            waitset, guard = self._waitset, self._guard
            self._waitset = self._guard = None
            self._attached.clear()
        if waitset is not None:
            waitset.attached = []
            delete_entity(waitset)
        delete_entity(guard)

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


NodeFactory = Callable[[list[str]], Node | Sequence[Node]]


def run(node_factory: NodeFactory, argv: Sequence[str] | None = None) -> int:
    """The standard node ``main``: build, spin until SIGINT/SIGTERM, close; returns the exit code.

    ``node_factory(argv)`` builds the node(s) from the arguments (without the program name; from
    ``sys.argv[1:]`` when ``argv`` is None). A :class:`ParameterError`, a malformed
    ``--ros-args`` or an invalid name while building stops the process with exit code 2 and one
    line naming the parameter; a clean stop (signal or every node closed) returns 0. Other
    exceptions propagate (a traceback, exit code 1).

    Typical use::

        def main(argv: Sequence[str] | None = None) -> int:
            return run(lambda args: TalkerNode(args).node, argv)
    """
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        built = node_factory(args)
    except (ParameterError, ArgumentError, InvalidNameError) as exc:
        get_logger("refuel").critical("%s", exc)
        shutdown_context()
        return PARAMETER_ERROR_EXIT_CODE
    nodes = [built] if isinstance(built, Node) else list(built)
    try:
        with Executor(nodes) as executor:
            executor.spin()
            if executor.stop_signal is not None:
                nodes[0].get_logger().info(
                    "stopping on %s", signal.Signals(executor.stop_signal).name
                )
    finally:
        for node in nodes:
            node.close()
    return max((node.exit_code for node in nodes), default=EXIT_OK)
