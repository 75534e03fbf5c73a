"""``refuel topic list [-t] | echo TOPIC [--once] [--count N] | hz TOPIC``.

The tools join the DDS graph as a hidden node (``_refuel_topic_<pid>``) on ``ROS_DOMAIN_ID``,
like ``ros2 topic`` without its daemon. ``echo`` and ``hz`` subscribe with a QoS that matches
every publisher of the topic (best-effort if any publisher is, transient-local if all are).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import threading
import time
from collections import deque

from refuel_bringup.cli_errors import EXIT_FAILURE, EXIT_USAGE, CliError
from refuel_bringup.commands.graph_tools import (
    cli_node,
    format_message,
    settled_graph,
    to_plain,
    wait_for_publishers,
)

#: Default discovery window of ``topic list`` / ``node list`` [s].
DEFAULT_SPIN_TIME_S = 2.0
#: Default wait for a publisher before ``echo``/``hz`` give up [s].
DEFAULT_WAIT_S = 10.0
#: ``hz`` prints one line per this period [s] (as ros2 topic hz does, once per second).
HZ_REPORT_PERIOD_S = 1.0
#: Default number of intervals in the ``hz`` window (ros2 topic hz's default window is 10000).
DEFAULT_HZ_WINDOW = 10_000
#: Reader depth for echo/hz [samples].
READER_DEPTH = 100


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="topic_command", metavar="ACTION", required=True)
    lst = sub.add_parser("list", help="topics with at least one endpoint")
    lst.add_argument("-t", "--show-types", action="store_true", help="print the types too")
    lst.add_argument("-v", "--verbose", action="store_true", help="publishers/subscriptions")
    lst.add_argument("--include-hidden-topics", action="store_true")
    lst.add_argument("--spin-time-s", type=float, default=DEFAULT_SPIN_TIME_S,
                     help="longest discovery window [s]")

    echo = sub.add_parser("echo", help="print the messages of a topic")
    echo.add_argument("topic")
    echo.add_argument("--once", action="store_true", help="print one message and exit")
    echo.add_argument("--count", type=int, default=0, help="exit after N messages (0: never)")
    echo.add_argument("--json", action="store_true", help="one JSON object per line")
    echo.add_argument("--timeout-s", type=float, default=0.0,
                      help="exit after this long [s] (0: never)")
    echo.add_argument("--wait-s", type=float, default=DEFAULT_WAIT_S,
                      help="how long to wait for a publisher [s]")

    hz = sub.add_parser("hz", help="measure the publishing rate of a topic")
    hz.add_argument("topic")
    hz.add_argument("--window", type=int, default=DEFAULT_HZ_WINDOW,
                    help="intervals in the statistics window")
    hz.add_argument("--duration-s", type=float, default=0.0,
                    help="exit after this long [s] (0: until Ctrl-C)")
    hz.add_argument("--wait-s", type=float, default=DEFAULT_WAIT_S,
                    help="how long to wait for a publisher [s]")


def run(args: argparse.Namespace) -> int:
    if args.topic_command == "list":
        return _list(args)
    if args.topic_command == "echo":
        return _echo(args)
    if args.topic_command == "hz":
        return _hz(args)
    raise CliError(f"unknown topic action {args.topic_command!r}", EXIT_USAGE)


def _positive(label: str, value: float, allow_zero: bool = True) -> None:
    ok = math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        raise CliError(f"{label} must be {'>= 0' if allow_zero else '> 0'}", EXIT_USAGE)


def _hidden(topic: str) -> bool:
    return any(token.startswith("_") for token in topic.split("/") if token)


def _list(args: argparse.Namespace) -> int:
    _positive("--spin-time-s", args.spin_time_s, allow_zero=False)
    with cli_node("topic") as node:
        topics = settled_graph(node, args.spin_time_s).topics()
    for name, info in topics.items():
        if _hidden(name) and not args.include_hidden_topics:
            continue
        line = name
        if args.show_types or args.verbose:
            line += f" [{', '.join(info.types)}]"
        if args.verbose:
            line += f" {len(info.publishers)} publishers, {len(info.subscriptions)} subscriptions"
        print(line)
    return 0


def _subscribe_plan(node: object, topic: str, wait_s: float) -> tuple[str, object]:
    from refuel_recording.topic_selection import plan_topics

    snapshot = wait_for_publishers(node, topic, wait_s)
    if snapshot is None:
        raise CliError(f"no publisher on {topic} after {wait_s:g} s", EXIT_FAILURE)
    plans = plan_topics(snapshot, wanted=[topic], depth=READER_DEPTH)
    if not plans:
        types = sorted({e.ros_type or e.dds_type for e in snapshot.publishers(topic)})
        raise CliError(f"cannot subscribe to {topic}: publishers disagree or unknown {types}")
    return plans[0].ros_type, plans[0].reader_qos


def _spin(node: object, stop: threading.Event, limit_s: float) -> None:
    from refuel_graph.executor import Executor

    deadline = None if not limit_s else time.monotonic() + limit_s

    def finished() -> bool:
        return stop.is_set() or (deadline is not None and time.monotonic() >= deadline)

    with Executor(node) as executor:  # type: ignore[arg-type]
        executor.spin_until(finished)


def _echo(args: argparse.Namespace) -> int:
    import refuel_msgs_py as msgs

    count = 1 if args.once else args.count
    if count < 0:
        raise CliError("--count must be >= 0", EXIT_USAGE)
    _positive("--timeout-s", args.timeout_s)
    _positive("--wait-s", args.wait_s)
    done = threading.Event()
    printed = 0
    with cli_node("echo") as node:
        ros_type, reader_qos = _subscribe_plan(node, args.topic, args.wait_s)

        def on_msg(msg: object) -> None:
            nonlocal printed
            if done.is_set():
                return
            if args.json:
                print(json.dumps(to_plain(msg)), flush=True)
            else:
                print(format_message(msg), flush=True)
            printed += 1
            if count and printed >= count:
                done.set()

        if ros_type not in msgs.ALL_TYPES:
            raise CliError(f"type {ros_type} of {args.topic} is unknown here")
        node.create_subscription(ros_type, args.topic, on_msg, reader_qos)
        _spin(node, done, args.timeout_s)
    if count and printed < count:
        print(f"refuel topic echo: {printed} of {count} messages before the timeout",
              file=sys.stderr)
        return EXIT_FAILURE
    return 0


def hz_line(stamps_ns: deque[int]) -> str | None:
    """``ros2 topic hz``-style report of receive times (ns), None with fewer than 2."""
    if len(stamps_ns) < 2:
        return None
    deltas = [(b - a) / 1e9 for a, b in zip(stamps_ns, list(stamps_ns)[1:], strict=False)]
    mean = statistics.fmean(deltas)
    rate = 1.0 / mean if mean > 0 else math.inf
    std = statistics.pstdev(deltas)
    return (
        f"average rate: {rate:.3f}\n"
        f"\tmin: {min(deltas):.3f}s max: {max(deltas):.3f}s std dev: {std:.5f}s "
        f"window: {len(deltas)}"
    )


def _hz(args: argparse.Namespace) -> int:
    if args.window < 1:
        raise CliError("--window must be >= 1", EXIT_USAGE)
    _positive("--duration-s", args.duration_s)
    _positive("--wait-s", args.wait_s)
    stamps: deque[int] = deque(maxlen=args.window + 1)
    lock = threading.Lock()
    stop = threading.Event()
    reported = 0
    with cli_node("hz") as node:
        ros_type, reader_qos = _subscribe_plan(node, args.topic, args.wait_s)

        def on_sample(sample: object) -> None:
            # Stamped here rather than with the batch's take time: one sample per call.
            with lock:
                stamps.append(time.monotonic_ns())

        node.create_subscription(ros_type, args.topic, on_sample, reader_qos, raw=True)

        def report() -> None:
            nonlocal reported
            while not stop.wait(HZ_REPORT_PERIOD_S):
                with lock:
                    line = hz_line(stamps)
                if line is not None:
                    print(line, flush=True)
                    reported += 1

        reporter = threading.Thread(target=report, daemon=True)
        reporter.start()
        try:
            _spin(node, threading.Event(), args.duration_s)
        finally:
            stop.set()
            reporter.join(timeout=2.0)
    with lock:
        final = hz_line(stamps)
    if final is None:
        print(f"refuel topic hz: fewer than 2 messages on {args.topic}", file=sys.stderr)
        return EXIT_FAILURE
    if not reported:
        print(final, flush=True)
    return 0
