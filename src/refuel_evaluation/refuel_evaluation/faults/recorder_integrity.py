"""Suite 8: the recorder's bags under kills, signals and truncation.

Real processes over real DDS on a private loopback domain: the recorder node
(``python -m refuel_recording.node``) records two topics fed by two numbered load publishers
(``python -m refuel_recording.load_publisher``: message ``i`` carries ``i``):

* **signal trials** (SIGINT, SIGTERM): once the streaming publisher's messages are on disk, a
  second one sends :data:`FINISHED_COUNT` messages and exits (every one acknowledged by the
  recorder); the stream still flows when the signal comes. The recorder must exit 0 with a
  complete bag; the finished topic must hold exactly what was published, the streaming one a
  non-empty gap-free prefix; the bag's total must equal the count the recorder logged at its
  close.
* **kill trials**: the recorder is SIGKILLed at a seeded random time while a publisher streams.
  The bag must never be scored as whole (``bag_integrity`` not complete, ``bag_summary``
  refuses it); ``repair_bag`` must recover every message up to the last complete chunk.
* **truncation trials**: a complete bag cut at seeded random offsets, judged the same way.

"Every message up to the last complete chunk" is counted by a second implementation: the
``mcap`` library's stream reader, which reads the damaged file record by record until the cut
(a chunk is only yielded once it is whole). The repaired bags are read back with ``rosbags``
(``AnyReader``), a second reader beside refuel_recording's own.
"""

from __future__ import annotations

import enum
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import refuel_msgs_py as msgs
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader
from refuel_graph.testing import demo_env, pick_domain_id
from refuel_recording.bag_reader import BagError, bag_integrity, bag_summary
from refuel_recording.bag_writer import Integrity
from refuel_recording.load_publisher import sequence_of
from refuel_recording.repair import repair_bag
from rosbags.highlevel import AnyReader

from refuel_evaluation.faults.common import Profile, SuiteResult

#: Trials per profile: kills of the recorder, truncations, trials per stop signal.
KILLS = {Profile.QUICK: 2, Profile.FULL: 100}
TRUNCATIONS = {Profile.QUICK: 10, Profile.FULL: 100}
SIGNAL_TRIALS = {Profile.QUICK: 1, Profile.FULL: 10}
#: The two recorded topics: one publisher finishes before the stop, one streams through it.
FINISHED_TOPIC = "/faults/finished"
STREAM_TOPIC = "/faults/stream"
#: Messages of the finishing publisher [count] and its rate [Hz] (about 1 s of traffic).
FINISHED_COUNT = 1000
FINISHED_RATE_HZ = 1000.0
#: The streaming publisher: more messages than any trial lasts (10 s), at this rate [Hz] (it
#: serialises them all before the first, so not many more).
STREAM_COUNT = 20_000
STREAM_RATE_HZ = 2000.0
#: Recorder settings: small chunks and a short flush period, so that a kill finds several
#: complete chunks on disk and one in progress [bytes, s].
CHUNK_BYTES = 16384
FLUSH_PERIOD_S = 0.2
#: The kill comes this long after the bag holds its first chunk [s] (seeded, uniform).
KILL_WINDOW_S = (0.1, 2.0)
#: The stop signal comes this long after the finishing publisher exited [s].
SIGNAL_AFTER_S = (0.1, 0.5)
#: Longest waits [s]: a process's end, the first chunk on disk (generous: loaded machines).
PROCESS_TIMEOUT_S = 60.0
FIRST_CHUNK_TIMEOUT_S = 60.0
_CLOSED = re.compile(r"closed .*: (\d+) messages")


class StopKind(enum.Enum):
    """How a recorder trial ends."""

    SIGINT = "sigint"
    SIGTERM = "sigterm"
    SIGKILL = "sigkill"


@dataclass
class BagCheck:
    """What one damaged bag showed: whether it was scored as whole, the messages the stream
    reader found up to the last complete chunk and those repair and rosbags recovered."""

    scored_whole: bool = False
    complete_chunk_messages: dict[str, int] = field(default_factory=dict)
    repaired_messages: dict[str, int] = field(default_factory=dict)
    gap_free: bool = True
    repaired_state: str = ""
    problems: list[str] = field(default_factory=list)


def stream_reader_counts(mcap: Path) -> dict[str, int]:
    """Messages per topic in the whole chunks of ``mcap`` (and any outside chunks), read with
    the ``mcap`` library's stream reader until the file ends or breaks off."""
    counts: Counter[str] = Counter()
    topics: dict[int, str] = {}
    with mcap.open("rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False, emit_chunks=False).records:
                if isinstance(record, Channel):
                    topics[record.id] = record.topic
                elif isinstance(record, Message):
                    counts[topics.get(record.channel_id, "?")] += 1
        except Exception:  # noqa: BLE001 - the cut (any decoding error) ends the good part
            pass
    return dict(counts)


def rosbags_sequences(bag: Path) -> dict[str, list[int]]:
    """The sequence numbers per topic of a readable bag, read with rosbags' AnyReader."""
    out: dict[str, list[int]] = {}
    with AnyReader([bag], default_typestore=msgs.typestore()) as reader:
        for conn, _, data in reader.messages(connections=reader.connections):
            message: Any = reader.deserialize(data, conn.msgtype)
            out.setdefault(conn.topic, []).append(sequence_of(str(message.data)))
    return out


def _scored_whole(bag: Path) -> bool:
    """True when the product would take ``bag`` for a whole run: complete by its integrity
    mark and readable by ``bag_summary``."""
    try:
        if bag_integrity(bag).state is not Integrity.COMPLETE:
            return False
        bag_summary(bag)
    except BagError:
        return False
    return True


def check_damaged(bag: Path) -> BagCheck:
    """Judge a damaged bag folder (one ``.mcap``): not whole; repair recovers the whole
    chunks' messages, as a gap-free prefix of each topic."""
    check = BagCheck()
    mcap = next(bag.glob("*.mcap"))
    check.scored_whole = _scored_whole(bag)
    if check.scored_whole:
        check.problems.append("the damaged bag was scored as whole")
    check.complete_chunk_messages = stream_reader_counts(mcap)
    try:
        repair_bag(bag)
    except BagError as exc:
        if sum(check.complete_chunk_messages.values()):
            check.problems.append(f"repair failed with whole chunks on disk: {exc}")
        return check
    try:
        check.repaired_state = bag_integrity(bag).state.value
        sequences = rosbags_sequences(bag)
    except Exception as exc:  # noqa: BLE001 - an unreadable repaired bag is the finding
        check.problems.append(f"repaired bag unreadable: {type(exc).__name__}: {exc}")
        return check
    check.repaired_messages = {t: len(s) for t, s in sequences.items()}
    check.gap_free = all(s == list(range(len(s))) for s in sequences.values())
    if check.repaired_state == Integrity.COMPLETE.value:
        check.problems.append("the repaired bag is marked complete")
    if not check.gap_free:
        check.problems.append("repaired messages are not a gap-free prefix")
    wanted = {t: n for t, n in check.complete_chunk_messages.items() if n}
    if check.repaired_messages != wanted:
        check.problems.append(f"repair recovered {check.repaired_messages}, the whole chunks "
                              f"hold {wanted}")
    return check


@contextmanager
def _process(cmd: list[str], env: dict[str, str]) -> Iterator[subprocess.Popen[str]]:
    """A child process, killed on the way out if it still runs."""
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate()


def _recorder_cmd(bag: Path, topics: list[str]) -> list[str]:
    return [sys.executable, "-m", "refuel_recording.node", "--ros-args",
            "-p", f"output:={bag}", "-p", f"topics:=[{','.join(topics)}]",
            "-p", f"chunk_size_bytes:={CHUNK_BYTES}", "-p", f"flush_period_s:={FLUSH_PERIOD_S}"]


def _publisher_cmd(topic: str, count: int, rate_hz: float) -> list[str]:
    return [sys.executable, "-m", "refuel_recording.load_publisher", "--topic", topic,
            "--count", str(count), "--rate-hz", str(rate_hz),
            "--match-timeout-s", str(PROCESS_TIMEOUT_S)]


def _wait_for_size(path: Path, size: int, proc: subprocess.Popen[str]) -> bool:
    deadline = time.monotonic() + FIRST_CHUNK_TIMEOUT_S
    while time.monotonic() < deadline and proc.poll() is None:
        if path.exists() and path.stat().st_size >= size:
            return True
        time.sleep(0.02)
    return False


def signal_trial(root: Path, kind: StopKind, rng: random.Random) -> dict[str, Any]:
    """One SIGINT/SIGTERM stop; returns its figures and ``problems``."""
    bag = root / f"{kind.value}"
    env = demo_env(pick_domain_id())
    problems: list[str] = []
    figures: dict[str, Any] = {"signal": kind.value, "problems": problems}
    sig = signal.SIGINT if kind is StopKind.SIGINT else signal.SIGTERM
    with _process(_recorder_cmd(bag, [FINISHED_TOPIC, STREAM_TOPIC]), env) as recorder, \
            _process(_publisher_cmd(STREAM_TOPIC, STREAM_COUNT, STREAM_RATE_HZ), env):
        # The finishing publisher starts once the stream is on disk, so the stop comes
        # mid-stream.
        if not _wait_for_size(bag / f"{bag.name}.mcap", 2 * CHUNK_BYTES, recorder):
            problems.append("the stream never reached the bag")
            return figures
        with _process(_publisher_cmd(FINISHED_TOPIC, FINISHED_COUNT, FINISHED_RATE_HZ),
                      env) as finished:
            try:
                _, pub_err = finished.communicate(timeout=PROCESS_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                problems.append("the finishing publisher did not finish")
                return figures
        if finished.returncode != 0:
            problems.append(f"publisher exit {finished.returncode}: {pub_err[-500:]}")
            return figures
        time.sleep(rng.uniform(*SIGNAL_AFTER_S))
        recorder.send_signal(sig)
        try:
            _, err = recorder.communicate(timeout=PROCESS_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            problems.append(f"the recorder did not stop on {kind.value}")
            return figures
    figures["recorder_exit"] = recorder.returncode
    if recorder.returncode != 0:
        problems.append(f"recorder exit {recorder.returncode} on {kind.value}: {err[-500:]}")
    closed = _CLOSED.findall(err)
    logged = int(closed[-1]) if closed else None
    figures["logged_messages"] = logged
    try:
        state = bag_integrity(bag).state.value
        summary = bag_summary(bag)
        sequences = rosbags_sequences(bag)
    except Exception as exc:  # noqa: BLE001 - an unreadable bag after a clean stop is the finding
        problems.append(f"bag unreadable after {kind.value}: {type(exc).__name__}: {exc}")
        return figures
    figures["integrity"] = state
    if state != Integrity.COMPLETE.value:
        problems.append(f"bag {state} after {kind.value}")
    ours = {t.topic: t.message_count for t in summary.topics if t.message_count}
    theirs = {t: len(s) for t, s in sequences.items()}
    figures["recorded"] = ours
    figures["published_finished"] = FINISHED_COUNT
    if ours != theirs:
        problems.append(f"our reader counts {ours}, rosbags {theirs}")
    if theirs.get(FINISHED_TOPIC) != FINISHED_COUNT:
        problems.append(f"{FINISHED_TOPIC}: {theirs.get(FINISHED_TOPIC)} recorded, "
                        f"{FINISHED_COUNT} published")
    if not theirs.get(STREAM_TOPIC):
        problems.append(f"{STREAM_TOPIC} recorded nothing: the stop did not come mid-stream")
    if any(s != list(range(len(s))) for s in sequences.values()):
        problems.append("a topic is not a gap-free prefix")
    if logged is None or logged != summary.message_count:
        problems.append(f"the recorder logged {logged} messages, the bag holds "
                        f"{summary.message_count}")
    return figures


def kill_trial(root: Path, index: int, rng: random.Random) -> tuple[dict[str, Any], Path | None]:
    """One SIGKILL of the recorder; returns its figures and the damaged bag's folder."""
    bag = root / f"kill{index}"
    env = demo_env(pick_domain_id())
    problems: list[str] = []
    figures: dict[str, Any] = {"problems": problems}
    delay = rng.uniform(*KILL_WINDOW_S)
    with _process(_recorder_cmd(bag, [STREAM_TOPIC]), env) as recorder, \
            _process(_publisher_cmd(STREAM_TOPIC, STREAM_COUNT, STREAM_RATE_HZ), env):
        if not _wait_for_size(bag / f"{bag.name}.mcap", 2 * CHUNK_BYTES, recorder):
            problems.append("the bag never reached two chunks")
            return figures, None
        time.sleep(delay)
        recorder.send_signal(signal.SIGKILL)
        recorder.wait(timeout=PROCESS_TIMEOUT_S)
    figures["kill_after_first_chunks_s"] = round(delay, 3)
    figures["mcap_bytes"] = (bag / f"{bag.name}.mcap").stat().st_size
    return figures, bag


def truncate_copy(source: Path, dest: Path, rng: random.Random) -> int:
    """Copy the bag folder ``source`` to ``dest`` and cut its ``.mcap`` at a random offset
    (1 byte to its size less 1); returns the offset [bytes]."""
    shutil.copytree(source, dest)
    mcap = next(dest.glob("*.mcap"))
    offset = rng.randint(1, mcap.stat().st_size - 1)
    with mcap.open("r+b") as f:
        f.truncate(offset)
    return offset


def run_suite(profile: Profile, seed_base: int, kills: int | None = None,
              truncations: int | None = None,
              signal_trials: int | None = None) -> SuiteResult:
    """Suite 8 (counts default to the profile's)."""
    start = time.perf_counter()
    n_kill = KILLS[profile] if kills is None else kills
    n_cut = TRUNCATIONS[profile] if truncations is None else truncations
    n_sig = SIGNAL_TRIALS[profile] if signal_trials is None else signal_trials
    rng = random.Random(f"recorder-integrity/{seed_base}")
    result = SuiteResult("recorder_integrity")
    with tempfile.TemporaryDirectory(prefix="refuel_faults_rec_") as tmp:
        root = Path(tmp)
        signals: list[dict[str, Any]] = []
        for i in range(n_sig):
            for kind in (StopKind.SIGINT, StopKind.SIGTERM):
                figures = signal_trial(root / f"sig{i}", kind, rng)
                signals.append(figures)
                result.failures.extend(f"{kind.value} trial {i}: {p}"
                                       for p in figures["problems"])
        kill_figures: list[dict[str, Any]] = []
        kill_start = time.perf_counter()
        for i in range(n_kill):
            figures, bag = kill_trial(root, i, rng)
            if bag is not None:
                check = check_damaged(bag)
                figures.update(whole_chunk_messages=sum(check.complete_chunk_messages.values()),
                               repaired_messages=sum(check.repaired_messages.values()),
                               scored_whole=check.scored_whole,
                               repaired_state=check.repaired_state)
                figures["problems"].extend(check.problems)
            kill_figures.append(figures)
            result.failures.extend(f"kill {i}: {p}" for p in figures["problems"])
        kill_wall_s = time.perf_counter() - kill_start
        cut_figures: list[dict[str, Any]] = []
        source = next((root / f"sig{i}" / StopKind.SIGINT.value for i in range(n_sig)
                       if (root / f"sig{i}" / StopKind.SIGINT.value).exists()), None)
        if n_cut and source is None:
            result.failures.append("no complete bag to truncate")
        for i in range(n_cut if source is not None else 0):
            assert source is not None
            offset = truncate_copy(source, root / f"cut{i}" / source.name, rng)
            check = check_damaged(root / f"cut{i}" / source.name)
            cut_figures.append({
                "offset_bytes": offset,
                "whole_chunk_messages": sum(check.complete_chunk_messages.values()),
                "repaired_messages": sum(check.repaired_messages.values()),
                "scored_whole": check.scored_whole,
            })
            result.failures.extend(f"cut {i} at {offset} B: {p}" for p in check.problems)
    result.trials = len(signals) + n_kill + len(cut_figures)
    result.figures = {
        "stop_signals": [{k: v for k, v in s.items() if k != "problems"} for s in signals],
        "kills": {
            "trials": n_kill,
            "scored_whole": sum(bool(k.get("scored_whole")) for k in kill_figures),
            "whole_chunk_messages": [k.get("whole_chunk_messages") for k in kill_figures],
            "repaired_messages": [k.get("repaired_messages") for k in kill_figures],
            "failed": sum(bool(k["problems"]) for k in kill_figures),
            "wall_time_per_trial_s": kill_wall_s / n_kill if n_kill else None,
        },
        "truncations": {
            "trials": len(cut_figures),
            "scored_whole": sum(c["scored_whole"] for c in cut_figures),
            "all_whole_chunks_recovered": all(
                c["whole_chunk_messages"] == c["repaired_messages"] for c in cut_figures),
            "offsets_bytes": [c["offset_bytes"] for c in cut_figures],
        },
        "chunk_bytes": CHUNK_BYTES,
        "flush_period_s": FLUSH_PERIOD_S,
        "second_readers": ["mcap.stream_reader (whole chunks of the damaged file)",
                           "rosbags.highlevel.AnyReader (repaired and complete bags)"],
    }
    result.wall_time_s = time.perf_counter() - start
    return result.finish()
