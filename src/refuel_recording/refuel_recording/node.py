"""The recorder node: raw CDR samples off DDS into a rosbag2 MCAP bag.

``python -m refuel_recording.node --ros-args --params-file config/recorder_node.yaml``
(or ``refuel bag record``). It records the listed ``topics`` or, with ``record_all``, every topic
that appears in the graph (polled every ``discovery_period_s``). Each topic is subscribed when its
first publisher is discovered, raw (no deserialisation), with a reader QoS that matches every
publisher (:mod:`refuel_recording.topic_selection`); the publishers' QoS goes into the bag
so ``ros2 bag play`` / ``refuel bag play`` republish with it. Each sample is written with its
receive time, or the node's ``/clock`` time when ``use_sim_time`` is set.

Shutdown: SIGINT/SIGTERM (or ``duration_s`` / ``max_messages``) stop the executor, the node's
shutdown callback closes the bag (summary, footer, ``metadata.yaml``). The current chunk is also
written to disk every ``flush_period_s``, so even SIGKILL loses at most that much
(``refuel bag repair`` rebuilds such a bag).
"""

from __future__ import annotations

import datetime as dt
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import refuel_msgs_py as msgs
from refuel_core.params import PARAMETER_ERROR_EXIT_CODE, ParameterError, param
from refuel_graph.arguments import ArgumentError
from refuel_graph.executor import Executor
from refuel_graph.log import get_logger
from refuel_graph.names import InvalidNameError
from refuel_graph.runtime import Node, RawSample

from refuel_recording.bag_writer import (
    DEFAULT_CHUNK_SIZE_BYTES,
    MIN_CHUNK_SIZE_BYTES,
    BagWriter,
    BagWriterError,
    Compression,
)
from refuel_recording.topic_selection import (
    DEFAULT_EXCLUDED_TOPICS,
    TopicPlan,
    plan_topics,
    to_bag_qos,
)

NODE_NAME = "recorder_node"
#: Default keep-last reader queue [samples]: a burst of ~20k msgs/s for 50 ms.
DEFAULT_QUEUE_DEPTH = 1000
#: Samples taken per topic per executor iteration: large, since writing a sample costs ~5 us
#: and the per-iteration WaitSet overhead is paid once per batch.
DEFAULT_BATCH = 1024


@dataclass(frozen=True)
class RecorderParams:
    """Parameters of the recorder node (``recorder_node: ros__parameters:``)."""

    output: str = param("", "bag folder to create; empty: bags/recording_<UTC time> (cwd)")
    topics: tuple[str, ...] = param([], "topics to record (fully qualified, e.g. /clock)")
    record_all: bool = param(False, "record every discovered topic (except exclude_topics)")
    exclude_topics: tuple[str, ...] = param(
        list(DEFAULT_EXCLUDED_TOPICS), "topics never recorded in record_all mode"
    )
    discovery_period_s: float = param(
        0.2, "how often the graph is polled for new publishers [s]", low=0.01, high=60.0
    )
    compression: Compression = param(Compression.NONE, "chunk compression: none, lz4 or zstd")
    chunk_size_bytes: int = param(
        DEFAULT_CHUNK_SIZE_BYTES, "uncompressed chunk size [bytes]", low=MIN_CHUNK_SIZE_BYTES
    )
    flush_period_s: float = param(
        1.0, "write the chunk in progress at least this often [s] (bounds SIGKILL loss)",
        low=0.01, high=3600.0,
    )
    keep_all: bool = param(
        True, "unbounded reader history: no sample lost while the recorder catches up (memory "
        "grows instead); false: keep-last queue_depth"
    )
    queue_depth: int = param(DEFAULT_QUEUE_DEPTH, "reader keep-last depth [samples]", low=1)
    batch_size: int = param(
        DEFAULT_BATCH, "samples taken from one topic per executor iteration", low=1
    )
    duration_s: float = param(0.0, "stop after this long [s]; 0: until shutdown", low=0.0)
    max_messages: int = param(0, "stop after this many messages; 0: no limit", low=0)

    def __post_init__(self) -> None:
        if not self.record_all and not self.topics:
            raise ParameterError("topics", "give topics to record or set record_all: true")
        bad = [t for t in (*self.topics, *self.exclude_topics) if not t.startswith("/")]
        if bad:
            raise ParameterError("topics", f"topic names must be absolute, got {bad}")


def default_output() -> Path:
    """``bags/recording_<UTC YYYYmmdd_HHMMSS>`` under the working directory."""
    stamp = dt.datetime.now(tz=dt.UTC).strftime("%Y%m%d_%H%M%S")
    return Path("bags") / f"recording_{stamp}"


class Recorder:
    """The node, its bag and its discovery/flush thread (built from ``argv``)."""

    def __init__(self, argv: Sequence[str]) -> None:
        self.node = Node(NODE_NAME, list(argv))
        try:
            self.params = self.node.declare_parameters(RecorderParams)
        except BaseException:
            self.node.close()
            raise
        self._log = self.node.get_logger()
        out = Path(self.params.output) if self.params.output else default_output()
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            self.bag = BagWriter(
                out,
                compression=self.params.compression,
                chunk_size_bytes=self.params.chunk_size_bytes,
            ).open()
        except (BagWriterError, OSError) as exc:
            self.node.close()
            # A bag that cannot be created is a configuration problem (exit status 2).
            raise ParameterError("output", str(exc)) from exc
        self._subscribed: set[str] = set()
        self._warned: set[str] = set()
        self._count = 0
        self._write_errors = 0
        self._stop_requested = threading.Event()
        self.executor: Executor | None = None
        self._started = time.monotonic()
        self.node.add_shutdown_callback(self.close)
        self._thread = threading.Thread(target=self._maintain, name="recorder", daemon=True)
        what = "all topics" if self.params.record_all else ", ".join(self.params.topics)
        self._log.info("recording %s to %s", what, out)

    # -- discovery --------------------------------------------------------------------------
    def discover(self) -> list[TopicPlan]:
        """Subscribe to the new topics the graph shows; returns what was added."""
        plans = plan_topics(
            self.node.graph(),
            wanted=None if self.params.record_all else self.params.topics,
            exclude=self.params.exclude_topics,
            already=self._subscribed,
            depth=self.params.queue_depth,
            keep_all=self.params.keep_all,
        )
        added = []
        for plan in plans:
            if plan.ros_type not in msgs.ALL_TYPES:
                if plan.topic not in self._warned:
                    self._warned.add(plan.topic)
                    self._log.warning(
                        "not recording %s: type %s is unknown here", plan.topic, plan.ros_type
                    )
                continue
            try:
                self.bag.add_topic(
                    plan.topic,
                    plan.ros_type,
                    offered_qos_profiles=[to_bag_qos(p) for p in plan.offered],
                )
                self.node.create_subscription(
                    plan.ros_type, plan.topic, self._on_sample, plan.reader_qos, raw=True
                )
            except (BagWriterError, RuntimeError, ValueError) as exc:
                if plan.topic not in self._warned:
                    self._warned.add(plan.topic)
                    self._log.error("cannot record %s: %s", plan.topic, exc)
                continue
            self._subscribed.add(plan.topic)
            added.append(plan)
            self._log.info(
                "recording %s [%s] (%s)", plan.topic, plan.ros_type, plan.reader_qos.describe()
            )
        return added

    # -- samples ----------------------------------------------------------------------------
    def _on_sample(self, sample: RawSample) -> None:
        stamp = self.node.now_ns() if self.node.use_sim_time else sample.received_ns
        try:
            self.bag.write(sample.topic, sample.data, stamp)
        except BagWriterError as exc:
            self._write_errors += 1
            if self._write_errors == 1:
                self._log.error("dropping a sample on %s: %s", sample.topic, exc)
            return
        self._count += 1
        limit = self.params.max_messages
        if limit and self._count >= limit:
            self.request_stop("max_messages reached")

    @property
    def message_count(self) -> int:
        return self._count

    # -- lifecycle --------------------------------------------------------------------------
    def request_stop(self, why: str) -> None:
        if not self._stop_requested.is_set():
            self._stop_requested.set()
            self._log.info("stopping: %s", why)
            if self.executor is not None:
                self.executor.shutdown()

    def _maintain(self) -> None:
        """Discovery and periodic flush on the wall clock (sim time may stand still)."""
        p = self.params
        next_flush = time.monotonic() + p.flush_period_s
        end = self._started + p.duration_s if p.duration_s else None
        while True:
            now = time.monotonic()
            wait_s = min(p.discovery_period_s, max(0.0, next_flush - now))
            if end is not None:
                wait_s = min(wait_s, max(0.0, end - now))
            if self._stop_requested.wait(wait_s) or self.node.closed:
                return
            try:
                self.discover()
            except Exception as exc:  # a graph hiccup must not end the recording
                self._log.error("discovery failed: %s: %s", type(exc).__name__, exc)
            now = time.monotonic()
            if now >= next_flush:
                next_flush = now + p.flush_period_s
                try:
                    self.bag.flush()
                except Exception as exc:
                    self._log.error("flush failed: %s: %s", type(exc).__name__, exc)
            if end is not None and now >= end:
                self.request_stop(f"duration of {p.duration_s:g} s reached")

    def spin(self) -> None:
        with Executor(self.node, batch_size=self.params.batch_size) as executor:
            self.executor = executor
            self.discover()
            self._thread.start()
            if not self._stop_requested.is_set():
                executor.spin()
            if executor.stop_signal is not None:
                self._log.info("stopping on signal %d", executor.stop_signal)
        self._stop_requested.set()

    def close(self) -> None:
        """Close the bag (idempotent); runs as the node's shutdown callback."""
        self._stop_requested.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)
        if self.bag.is_open:
            self.bag.close()
            self._log.info(
                "closed %s: %d messages on %d topics",
                self.bag.path, self.bag.message_count, len(self.bag.topics),
            )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: exit 0 after a clean stop, 2 for bad parameters or an output that cannot be
    created."""
    import sys

    args = list(sys.argv[1:] if argv is None else argv)
    log = get_logger(NODE_NAME)
    try:
        recorder = Recorder(args)
    except (ParameterError, ArgumentError, InvalidNameError) as exc:
        log.critical("%s", exc)
        return PARAMETER_ERROR_EXIT_CODE
    try:
        recorder.spin()
    finally:
        recorder.node.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
