"""A publisher process that sends numbered ``std_msgs/String`` messages as fast as it can.

Used by the recorder benchmark and tests: ``python -m refuel_recording.load_publisher
--topic /bench --count 20000 --payload-bytes 200``. Message ``i`` carries ``i`` as a fixed-width
decimal at the start of its text (:func:`sequence_of` reads it back), so a reader can check
that every message arrived exactly once. The writer is reliable and keep-all, so it is throttled
by the readers instead of overwriting samples; after the last message it waits until every
sample was acknowledged (bounded by ``--linger-s``). Prints ``published N in T s`` on stdout.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

import refuel_msgs_py as msgs
from refuel_graph.runtime import Node
from refuel_msgs_py import MessageError

from refuel_graph import qos

TOPIC_TYPE = "std_msgs/msg/String"
#: Width of the sequence number at the start of each text (up to 10^10 - 1 messages).
SEQUENCE_DIGITS = 10
#: CDR overhead of a std_msgs/String: encapsulation header (4), length (4), terminating NUL (1).
STRING_CDR_OVERHEAD_BYTES = 9
#: Back-off after a write the reliable writer could not place (its history was full) [s].
RETRY_SLEEP_S = 0.001


def payload(i: int, payload_bytes: int) -> bytes:
    """CDR bytes of message ``i``, ``payload_bytes`` long in total (at least the minimum)."""
    text_len = max(SEQUENCE_DIGITS, payload_bytes - STRING_CDR_OVERHEAD_BYTES)
    text = f"{i:0{SEQUENCE_DIGITS}d}".ljust(text_len, "x")
    return msgs.serialize(msgs.get_class(TOPIC_TYPE)(data=text))


def sequence_of(text: str) -> int:
    """The sequence number a load message's text starts with."""
    return int(text[:SEQUENCE_DIGITS])


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="load_publisher", description=__doc__)
    parser.add_argument("--topic", default="/bench/load")
    parser.add_argument("--count", type=int, default=20_000)
    parser.add_argument("--payload-bytes", type=int, default=200)
    parser.add_argument("--subscribers", type=int, default=1, help="wait for this many readers")
    parser.add_argument("--match-timeout-s", type=float, default=20.0)
    parser.add_argument("--linger-s", type=float, default=10.0, help="max wait for acks [s]")
    parser.add_argument("--rate-hz", type=float, default=0.0, help="0: as fast as possible")
    args, ros_argv = parser.parse_known_args(list(sys.argv[1:] if argv is None else argv))
    if args.count < 1 or args.payload_bytes < 1 or args.subscribers < 0:
        parser.error("--count, --payload-bytes must be >= 1 and --subscribers >= 0")

    keep_all = qos.QosProfile(history=qos.History.KEEP_ALL)
    with Node("load_publisher", ros_argv) as node:
        pub = node.create_publisher(TOPIC_TYPE, args.topic, keep_all)
        if args.subscribers and not pub.wait_for_matched(args.subscribers, args.match_timeout_s):
            print(f"no subscriber matched on {args.topic}", file=sys.stderr)
            return 1
        datas = [payload(i, args.payload_bytes) for i in range(args.count)]
        period = 1.0 / args.rate_hz if args.rate_hz > 0 else 0.0
        start = time.perf_counter()
        retries = 0
        for i, data in enumerate(datas):
            while True:
                try:
                    pub.publish_raw(data)
                    break
                except MessageError:
                    retries += 1
                    time.sleep(RETRY_SLEEP_S)
            if period:
                delay = start + (i + 1) * period - time.perf_counter()
                if delay > 0:
                    time.sleep(delay)
        elapsed = time.perf_counter() - start
        _wait_acks(pub, args.linger_s)
        print(f"published {args.count} in {elapsed:.6f} s ({retries} retries)", flush=True)
    return 0


def _wait_acks(pub: object, timeout_s: float) -> None:
    """Block until readers acknowledged everything (cyclonedds ``wait_for_acks``), bounded."""
    writer = getattr(pub, "_writer", None)
    wait = getattr(writer, "wait_for_acks", None)
    if callable(wait):
        try:
            wait(int(timeout_s * 1e9))
            return
        except Exception:
            pass
    time.sleep(min(timeout_s, 1.0))


if __name__ == "__main__":
    raise SystemExit(main())
