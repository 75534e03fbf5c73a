"""Suite 4 (part): fuzzing of the message conversions and of the CDR decoder.

Seeded ``numpy`` generation (no run-time Hypothesis): valid messages of the receiver, drogue and
command topics are built through :mod:`refuel_msgs_py.convert`, then one to three of their
numbers are replaced by NaN, +-Inf, huge values or random ones, frame ids and stamps are
changed, hose-point arrays emptied, and the quaternion scaled off unit length. Every conversion
must return a finite record or None, never raise; decoding truncated or random CDR must raise an
``Exception`` (a clean error), never crash. The node callbacks (``_on_*`` with their gates) are
fuzzed by :mod:`refuel_evaluation.faults.node_fuzzing`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from refuel_core.records import ActuatorCommand, AircraftState, DrogueState
from refuel_msgs_py import convert, deserialize, ros_type_of, serialize, to_time_msg

from refuel_evaluation.faults.common import Profile, SuiteResult

#: Messages per topic per profile.
MESSAGES = {Profile.QUICK: 200, Profile.FULL: 10_000}
#: Special values a fuzzed number takes (besides a random one).
SPECIAL = (math.nan, math.inf, -math.inf, 1e308, -1e308, 1e30, 0.0)
#: Stamps far in the past/future [s].
FAR_STAMPS_S = (0.0, 2.0e9, 1.0e-9)
#: Longest random CDR blob [bytes].
MAX_RANDOM_BYTES = 512


def aircraft(rng: np.random.Generator) -> AircraftState:
    def v() -> np.ndarray:
        return rng.normal(size=3)

    return AircraftState(float(rng.uniform(0, 100)), v(), v() + [60, 0, 0], v(), v() * 0.1,
                         v() * 0.1, 60.0, 0.05, 0.0, v() * 0.05, 0.6, v(), v())


def drogue(rng: np.random.Generator) -> DrogueState:
    return DrogueState(float(rng.uniform(0, 100)), rng.normal(size=3), rng.normal(size=3), 100.0,
                       rng.normal(size=(int(rng.integers(0, 6)), 3)))


def _numeric_slots(msg: Any, path: str = "") -> list[tuple[Any, str]]:
    """(owner, attribute) of every float field of a message, nested and in lists."""
    slots: list[tuple[Any, str]] = []
    if not dataclasses.is_dataclass(msg):
        return slots
    for f in dataclasses.fields(msg):
        value = getattr(msg, f.name)
        if isinstance(value, float):
            slots.append((msg, f.name))
        elif isinstance(value, list):
            for item in value:
                slots.extend(_numeric_slots(item, path))
        elif dataclasses.is_dataclass(value):
            slots.extend(_numeric_slots(value, path))
    return slots


def mutate(msg: Any, rng: np.random.Generator) -> None:
    """Change one to three numbers of ``msg`` and, at random, its frame, stamp or arrays."""
    slots = _numeric_slots(msg)
    for _ in range(int(rng.integers(1, 4))):
        if not slots:
            break
        owner, name = slots[int(rng.integers(len(slots)))]
        pick = int(rng.integers(len(SPECIAL) + 1))
        value = float(rng.normal() * 10 ** rng.uniform(-3, 12)) if pick == len(SPECIAL) \
            else SPECIAL[pick]
        object.__setattr__(owner, name, value)
    header = getattr(msg, "header", None)
    if header is not None and rng.random() < 0.3:
        object.__setattr__(header, "frame_id", str(rng.choice(["", "base_link", "wrong", "é"])))
    if header is not None and rng.random() < 0.3:
        object.__setattr__(header, "stamp",
                           to_time_msg(FAR_STAMPS_S[int(rng.integers(3))]))
    if hasattr(msg, "hose_points_map_m") and rng.random() < 0.2:
        object.__setattr__(msg, "hose_points_map_m", [])
    quat = getattr(msg, "orientation_map", None)
    if quat is not None and rng.random() < 0.3:
        scale = float(rng.choice([0.0, 0.5, 2.0, 1e6]))
        for axis in ("x", "y", "z", "w"):
            object.__setattr__(quat, axis, getattr(quat, axis) * scale)


def _finite_record(record: Any) -> bool:
    if record is None:
        return True
    if isinstance(record, tuple):
        return True  # command_from_msg keeps non-finite values by contract (the switch judges)
    return bool(record.is_finite())


def run_suite(profile: Profile, seed_base: int, messages: int | None = None) -> SuiteResult:
    """Suite 4 (conversions and CDR) over ``messages`` per topic."""
    start = time.perf_counter()
    n = MESSAGES[profile] if messages is None else messages
    rng = np.random.default_rng(seed_base)
    result = SuiteResult("fuzzing")
    makers: dict[str, tuple[Callable[[], Any], Callable[[Any], Any]]] = {
        "aircraft_state": (lambda: convert.aircraft_state_to_msg(aircraft(rng), 1),
                           convert.aircraft_state_from_msg),
        "drogue_state": (lambda: convert.drogue_state_to_msg(drogue(rng), 1, False),
                         convert.drogue_state_from_msg),
        "actuator_command": (
            lambda: convert.command_to_msg(
                ActuatorCommand(*rng.normal(size=4)), t_s=1.0, step=1, source="ampc"),
            convert.command_from_msg),
    }
    figures: dict[str, Any] = {}
    for topic, (make, decode) in makers.items():
        rejected = accepted = raised = non_finite = 0
        cdr_clean = cdr_decoded = cdr_crashed = 0
        for _ in range(n):
            msg = make()
            mutate(msg, rng)
            try:
                with np.errstate(all="ignore"):
                    record = decode(msg)
            except Exception as exc:  # noqa: BLE001 - an escaping exception is the finding
                raised += 1
                if raised <= 3:
                    result.failures.append(f"{topic}: {type(exc).__name__}: {exc}")
                continue
            if record is None:
                rejected += 1
            elif _finite_record(record):
                accepted += 1
            else:
                non_finite += 1
            blob = serialize(make())
            cut = bytes(blob[: int(rng.integers(0, len(blob)))]) if rng.random() < 0.5 else \
                rng.integers(0, 256, int(rng.integers(0, MAX_RANDOM_BYTES)),
                             dtype=np.uint8).tobytes()
            try:
                deserialize(ros_type_of(msg), cut)
                cdr_decoded += 1
            except Exception:  # noqa: BLE001 - a clean error is what is wanted
                cdr_clean += 1
            except BaseException:  # noqa: BLE001 - anything else crashed the decoder
                cdr_crashed += 1
        if non_finite:
            result.failures.append(f"{topic}: {non_finite} non-finite records passed")
        if cdr_crashed:
            result.failures.append(f"{topic}: CDR decoding crashed {cdr_crashed} times")
        figures[topic] = {"messages": n, "rejected": rejected, "accepted_finite": accepted,
                          "exceptions": raised, "non_finite_passed": non_finite,
                          "cdr_refused_cleanly": cdr_clean, "cdr_decoded_anyway": cdr_decoded,
                          "cdr_crashes": cdr_crashed}
    result.trials = n * len(makers)
    result.figures = {"topics": figures,
                      "node_callbacks": "suite fuzzing_node_callbacks (node_fuzzing)"}
    result.wall_time_s = time.perf_counter() - start
    return result.finish()
