"""Say go to a mission's sim once its graph is ready: the start gate of ``ros2 launch``.

    python -m refuel_bringup.start_gate --run-id N --node /sim_node ... [--recorder /recorder_node]

``refuel mission`` waits until every launched node is in the graph, their endpoints match and
the recorder reads every topic they publish (:func:`refuel_bringup.orchestration.
process_manager.readiness_problems`), then publishes the run identity on ``/refuel/start``
(transient-local ``std_msgs/UInt64``); the sim holds step 0 until then. Under ``ros2 launch``
there is no refuel process manager: ``launch/mission.launch.py`` starts this module beside the
nodes to do the same. It stays up after the go (a transient-local sample lives as long as its
writer) until SIGINT/SIGTERM, and exits 1 when the graph is not ready within ``--timeout-s``.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Sequence
from types import FrameType

from refuel_graph.qos import TRANSIENT_LOCAL
from refuel_graph.runtime import Node
from refuel_msgs_py.gen.std_msgs import UInt64

from refuel_bringup.orchestration.launch_file import DEFAULT_READY_TIMEOUT_S
from refuel_bringup.orchestration.process_manager import (
    POLL_PERIOD_S,
    START_TOPIC,
    readiness_problems,
)

#: The gate's own node name (a leading underscore hides it, as ROS 2 does).
GATE_NODE_NAME = "_refuel_start_gate"
#: Exit status when the graph did not become ready in time (or the gate was stopped first).
EXIT_NOT_READY = 1


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m refuel_bringup.start_gate", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--run-id", type=int, required=True, help="the run identity to announce")
    parser.add_argument(
        "--node", dest="nodes", action="append", default=[], metavar="/NAME",
        help="a launched ROS node that must be in the graph (repeat)",
    )
    parser.add_argument(
        "--recorder", default=None, metavar="/NAME",
        help="the recorder node that must read every topic the nodes publish",
    )
    parser.add_argument(
        "--topic", dest="topics", action="append", default=None, metavar="/TOPIC",
        help="wait for these topics only (default: every topic the nodes publish and read)",
    )
    parser.add_argument(
        "--timeout-s", type=float, default=DEFAULT_READY_TIMEOUT_S,
        help="longest wait for the graph [s]",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Wait for readiness, publish the go, hold it until stopped; the exit status."""
    args = _parser().parse_args(argv)
    stop = threading.Event()

    def on_signal(_signum: int, _frame: FrameType | None) -> None:
        stop.set()

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, on_signal)
    with Node(GATE_NODE_NAME, []) as node:
        timer = threading.Timer(args.timeout_s, stop.set)
        timer.daemon = True
        timer.start()
        problems = ["no graph snapshot yet"]
        while not stop.is_set():
            problems = readiness_problems(node.graph(), args.nodes, args.topics, args.recorder)
            if not problems:
                break
            stop.wait(POLL_PERIOD_S)
        timer.cancel()
        if problems:
            print(f"start gate: graph not ready: {'; '.join(problems)}", file=sys.stderr)
            return EXIT_NOT_READY
        node.create_publisher(UInt64, START_TOPIC, TRANSIENT_LOCAL).publish(
            UInt64(data=args.run_id)
        )
        print(f"start gate: graph ready, run {args.run_id}: go", flush=True)
        stop.wait()
    return 0


if __name__ == "__main__":
    sys.exit(main())
