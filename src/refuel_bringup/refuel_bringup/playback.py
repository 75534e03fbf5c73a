"""``refuel bag play``: republish a bag's messages with their recorded types, QoS and timing.

Every topic gets a publisher with the QoS its publishers offered when it was recorded
(``offered_qos_profiles``; the ROS default profile when none was stored). Messages go out as the
recorded CDR bytes (no decoding), paced by their log times divided by ``--rate``. ``/clock``
(rosgraph_msgs/Clock, the clock publisher profile) carries the bag time: once per message and,
between messages, at ``--clock-rate-hz``, so ``use_sim_time`` nodes follow the replay. A bag that
itself contains ``/clock`` (a recorded simulation) replays that instead of a generated one.

The pacing is a pure function (:func:`wall_offset_s`), the publishing loop a thin layer on
refuel_graph.
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from types import FrameType

import refuel_msgs_py as msgs
from refuel_graph.qos import CLOCK_PUBLISHER
from refuel_graph.runtime import Node
from refuel_recording.topic_selection import from_bag_qos

from refuel_bringup.cli_errors import EXIT_USAGE, CliError
from refuel_recording import BagError, open_bag

CLOCK_TOPIC = "/clock"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
#: Node name of the player (ros2 bag play uses ``rosbag2_player``).
PLAYER_NODE_NAME = "refuel_player"
#: Discovery poll period while waiting for subscribers [s].
MATCH_POLL_S = 0.02
#: Shortest wait for subscribers, and how long they must stay matched [s]: SPDP + SEDP on
#: loopback complete in ~0.1 s, so 0.5 s sees subscribers that already run.
MIN_MATCH_WAIT_S = 0.5
MATCH_SETTLE_S = 0.2
#: Exit status when the bag cannot be read.
EXIT_BAD_BAG = 1


def wall_offset_s(log_time_ns: int, bag_start_ns: int, rate: float) -> float:
    """Seconds after playback start at which a message logged at ``log_time_ns`` is sent."""
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate must be > 0, got {rate}")
    return (log_time_ns - bag_start_ns) / 1e9 / rate


def clock_ticks_ns(from_ns: int, to_ns: int, period_ns: int) -> Iterator[int]:
    """Bag times strictly between two messages at which an extra /clock is due."""
    if period_ns <= 0:
        return
    t = from_ns + period_ns
    while t < to_ns:
        yield t
        t += period_ns


@contextmanager
def _stop_on_signals(stop: threading.Event) -> Iterator[None]:
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(_signum: int, _frame: FrameType | None) -> None:
        stop.set()

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def _wait_for_subscribers(node: object, publishers: Mapping[str, object], timeout_s: float) -> None:
    """Give discovery up to ``timeout_s`` to match the subscriptions the graph shows.

    Returns early once at least ``MIN_MATCH_WAIT_S`` has passed and every publisher has been
    matched with as many subscriptions as the graph lists on its topic for ``MATCH_SETTLE_S``.
    """
    start = time.monotonic()
    deadline = start + timeout_s
    matched_since: float | None = None
    while True:
        now = time.monotonic()
        if now >= deadline:
            return
        graph = node.graph()  # type: ignore[attr-defined]
        matched = all(
            pub.matched_count() >= len(graph.subscriptions(topic))  # type: ignore[attr-defined]
            for topic, pub in publishers.items()
        )
        if not matched:
            matched_since = None
        elif matched_since is None:
            matched_since = now
        elif now - start >= MIN_MATCH_WAIT_S and now - matched_since >= MATCH_SETTLE_S:
            return
        time.sleep(MATCH_POLL_S)


def play_main(args: argparse.Namespace) -> int:
    """Run ``refuel bag play`` with parsed arguments (see :mod:`refuel_bringup.commands.bag`)."""
    if not (math.isfinite(args.rate) and args.rate > 0):
        raise CliError("--rate must be > 0", EXIT_USAGE)
    if not (math.isfinite(args.clock_rate_hz) and args.clock_rate_hz >= 0):
        raise CliError("--clock-rate-hz must be >= 0", EXIT_USAGE)
    if not (math.isfinite(args.wait_for_subscribers_s) and args.wait_for_subscribers_s >= 0):
        raise CliError("--wait-for-subscribers-s must be >= 0", EXIT_USAGE)

    stop = threading.Event()
    played = 0
    try:
        with open_bag(args.bag) as bag, _stop_on_signals(stop):
            topics = bag.topics
            selected = list(args.topics) if args.topics else list(topics)
            unknown = [t for t in selected if t not in topics]
            if unknown:
                raise CliError(f"topics not in the bag: {unknown}", EXIT_USAGE)
            missing_types = [t for t in selected if topics[t].ros_type not in msgs.ALL_TYPES]
            if missing_types:
                print(
                    f"refuel bag play: skipping topics of unknown types: {missing_types}",
                    file=sys.stderr,
                )
            selected = [t for t in selected if t not in missing_types]
            if not selected:
                raise CliError("nothing to play", EXIT_USAGE)
            summary = bag.summary
            own_clock = not args.no_clock and CLOCK_TOPIC not in selected
            with Node(PLAYER_NODE_NAME, []) as node:
                pubs = {
                    t: node.create_publisher(
                        topics[t].ros_type, t, from_bag_qos(topics[t].offered_qos)
                    )
                    for t in selected
                }
                clock_pub = (
                    node.create_publisher(CLOCK_TYPE, CLOCK_TOPIC, CLOCK_PUBLISHER)
                    if own_clock
                    else None
                )
                every = dict(pubs)
                if clock_pub is not None:
                    every[CLOCK_TOPIC] = clock_pub
                _wait_for_subscribers(node, every, args.wait_for_subscribers_s)
                clock_cls = msgs.get_class(CLOCK_TYPE)

                def publish_clock(t_ns: int) -> None:
                    if clock_pub is not None:
                        clock_pub.publish(clock_cls(clock=msgs.time_msg_from_ns(t_ns)))

                period_ns = round(1e9 / args.clock_rate_hz) if args.clock_rate_hz else 0
                while not stop.is_set():
                    played += _play_once(
                        bag,
                        selected,
                        pubs,
                        summary.start_ns,
                        args.rate,
                        period_ns,
                        publish_clock,
                        stop,
                    )
                    if not args.loop:
                        break
    except BagError as exc:
        print(f"refuel bag play: error: {exc}", file=sys.stderr)
        return EXIT_BAD_BAG
    print(f"refuel bag play: published {played} messages", file=sys.stderr)
    return 0


def _play_once(
    bag: object,
    selected: list[str],
    pubs: Mapping[str, object],
    start_ns: int,
    rate: float,
    clock_period_ns: int,
    publish_clock: Callable[[int], None],
    stop: threading.Event,
) -> int:
    wall_start = time.monotonic()
    previous_ns = start_ns
    count = 0

    def sleep_until(t_ns: int) -> bool:
        delay = wall_start + wall_offset_s(t_ns, start_ns, rate) - time.monotonic()
        if delay > 0:
            return not stop.wait(delay)
        return not stop.is_set()

    publish_clock(start_ns)
    for m in bag.messages(topics=selected, raw=True):  # type: ignore[attr-defined]
        for tick in clock_ticks_ns(previous_ns, m.log_time_ns, clock_period_ns):
            if not sleep_until(tick):
                return count
            publish_clock(tick)
        if not sleep_until(m.log_time_ns):
            return count
        publish_clock(m.log_time_ns)
        pubs[m.topic].publish_raw(m.message)  # type: ignore[attr-defined]
        previous_ns = m.log_time_ns
        count += 1
    return count
