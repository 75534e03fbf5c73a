"""``refuel bag info | play | record | repair``."""

from __future__ import annotations

import argparse
import datetime as dt
import json
import sys
from typing import Any

from refuel_bringup.cli_errors import EXIT_USAGE, CliError

#: Bytes per mebibyte (IEC 80000-13), for human-readable sizes.
BYTES_PER_MIB = 1024 * 1024
#: Exit status of ``bag info`` on a truncated or corrupt bag.
EXIT_BAD_BAG = 1


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="bag_command", metavar="ACTION", required=True)

    info = sub.add_parser("info", help="summarise a bag and verify its chunks")
    info.add_argument("bag", help="bag folder (or a .mcap file)")
    info.add_argument("--json", action="store_true", help="machine-readable output")
    info.add_argument(
        "--no-verify", action="store_true", help="read only the index (skip the CRC check)"
    )

    play = sub.add_parser("play", help="republish a bag with its QoS, publishing /clock")
    play.add_argument("bag")
    play.add_argument("--rate", type=float, default=1.0, help="playback rate factor (> 0)")
    play.add_argument("--loop", action="store_true", help="play again from the start")
    play.add_argument("--topics", nargs="+", metavar="TOPIC", help="only these topics")
    play.add_argument(
        "--clock-rate-hz",
        type=float,
        default=100.0,
        help="rate of /clock messages between recorded messages [Hz] (0: only with messages)",
    )
    play.add_argument("--no-clock", action="store_true", help="do not publish /clock")
    play.add_argument(
        "--wait-for-subscribers-s",
        type=float,
        default=2.0,
        help="longest wait for running subscribers to match before the first message [s]",
    )

    record = sub.add_parser("record", help="record topics (the recorder node, in this process)")
    record.add_argument("topics", nargs="*", help="topics to record (none: --all)")
    record.add_argument("-a", "--all", action="store_true", help="record every discovered topic")
    record.add_argument("-o", "--output", help="bag folder to create")
    record.add_argument(
        "--compression", choices=("none", "lz4", "zstd"), default=None, help="chunk compression"
    )
    record.add_argument("--duration-s", type=float, default=None, help="stop after this long")
    record.add_argument("--params-file", default=None, help="recorder_node parameter YAML")

    repair = sub.add_parser("repair", help="rebuild a bag a killed recorder left behind")
    repair.add_argument("bag")
    repair.add_argument("-o", "--output", help="write the repaired bag here (default: in place)")
    repair.add_argument(
        "--json", action="store_true", help="machine-readable report of what was kept and lost"
    )


def run(args: argparse.Namespace) -> int:
    action = args.bag_command
    if action == "info":
        return _info(args)
    if action == "repair":
        return _repair(args)
    if action == "play":
        from refuel_bringup.playback import play_main

        return play_main(args)
    if action == "record":
        return _record(args)
    raise CliError(f"unknown bag action {action!r}", EXIT_USAGE)


def _stamp(t_ns: int) -> str:
    t_s = t_ns / 1e9
    try:
        when = dt.datetime.fromtimestamp(t_s, tz=dt.UTC).strftime("%Y-%m-%d %H:%M:%S.%f UTC")
    except (OverflowError, OSError, ValueError):
        when = "out of range"
    return f"{when} ({t_ns // 1_000_000_000}.{t_ns % 1_000_000_000:09d})"


def _qos_text(qos: Any) -> str:
    if not qos:
        return "-"
    first = qos[0]
    hist = (
        "keep_all"
        if first.history.name == "KEEP_ALL"
        else f"keep_last({first.depth})"
    )
    return f"{first.reliability.name.lower()}, {first.durability.name.lower()}, {hist}"


def _info(args: argparse.Namespace) -> int:
    from refuel_recording.bag_reader import BagError, bag_integrity, bag_summary

    try:
        summary = bag_summary(args.bag, verify=not args.no_verify)
        integrity = bag_integrity(args.bag)
    except BagError as exc:
        print(f"refuel bag info: error: {exc}", file=sys.stderr)
        return EXIT_BAD_BAG
    if args.json:
        doc = {
            "path": str(summary.path),
            "files": [f.name for f in summary.files],
            "metadata_yaml": summary.has_metadata_yaml,
            "size_bytes": summary.size_bytes,
            "message_count": summary.message_count,
            "start_ns": summary.start_ns,
            "end_ns": summary.end_ns,
            "duration_s": summary.duration_s,
            "chunk_count": summary.chunk_count,
            "compression": list(summary.compression),
            "verified": summary.verified,
            "integrity": integrity.state.value,
            "partial": integrity.partial,
            "integrity_reason": integrity.reason,
            "repair": integrity.repair_report,
            "topics": [
                {
                    "topic": t.topic,
                    "type": t.ros_type,
                    "message_count": t.message_count,
                    "type_hash": t.type_hash,
                    "qos": _qos_text(t.offered_qos),
                }
                for t in summary.topics
            ],
        }
        print(json.dumps(doc, indent=2))
        return 0
    meta = "" if summary.has_metadata_yaml else " (no metadata.yaml: read from the .mcap)"
    lines = [
        f"Files:             {', '.join(f.name for f in summary.files)}{meta}",
        f"Bag size:          {summary.size_bytes / BYTES_PER_MIB:.3f} MiB",
        "Storage id:        mcap",
        f"Duration:          {summary.duration_s:.9f} s",
        f"Start:             {_stamp(summary.start_ns)}",
        f"End:               {_stamp(summary.end_ns)}",
        f"Messages:          {summary.message_count}",
        f"Integrity:         {integrity.state.value} ({integrity.reason})",
    ]
    if summary.verified:
        comp = ", ".join(summary.compression) or "none"
        lines.append(
            f"Chunks:            {summary.chunk_count} (compression: {comp}), "
            "all CRCs and counts verified"
        )
    lines.append("Topic information:")
    width = max((len(t.topic) for t in summary.topics), default=0)
    for t in summary.topics:
        lines.append(
            f"  {t.topic:<{width}} | {t.ros_type} | {t.message_count} msgs | "
            f"QoS {_qos_text(t.offered_qos)}"
        )
    print("\n".join(lines))
    return 0


def _repair(args: argparse.Namespace) -> int:
    from refuel_recording.repair import repair_bag

    from refuel_recording import BagError

    try:
        result = repair_bag(args.bag, output=args.output)
    except BagError as exc:
        print(f"refuel bag repair: error: {exc}", file=sys.stderr)
        return EXIT_BAD_BAG
    if args.json:
        print(json.dumps(result.as_dict(), indent=2))
        return 0
    lost = f", {result.chunks_damaged} chunks lost" if result.chunks_damaged else ""
    print(
        f"repaired {result.output}: {result.messages_recovered} messages from "
        f"{result.chunks_recovered} sound chunks{lost}; topics: {', '.join(result.topics)}"
    )
    print(
        f"  marked refuel.integrity: repaired; messages lost: {result.messages_lost_text}"
        + ("" if result.data_complete else " (the file ends early: its tail is unknown)")
    )
    for lost_range in result.lost:
        print(f"  lost: {lost_range.describe()}")
    if result.backup is not None:
        print(f"  original kept as {result.backup}")
    return 0


def _record(args: argparse.Namespace) -> int:
    from refuel_recording import node as recorder_node

    argv: list[str] = []
    if args.duration_s is not None and not args.duration_s > 0:
        raise CliError("--duration-s must be > 0", EXIT_USAGE)
    if not args.topics and not args.all:
        raise CliError("give topics to record or --all", EXIT_USAGE)
    overrides = [
        f"topics:={json.dumps(list(args.topics))}",
        f"record_all:={'true' if args.all else 'false'}",
    ]
    if args.output:
        overrides.append(f"output:={json.dumps(args.output)}")
    if args.compression:
        overrides.append(f"compression:={args.compression}")
    if args.duration_s is not None:
        overrides.append(f"duration_s:={args.duration_s}")
    argv.append("--ros-args")
    if args.params_file:
        argv += ["--params-file", args.params_file]
    for o in overrides:
        argv += ["-p", o]
    return recorder_node.main(argv)
