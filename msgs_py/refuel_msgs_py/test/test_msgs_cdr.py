"""CDR of refuel_msgs_py against two other implementations (rosbags, mcap_ros2), and bad bytes.

For every provided type, random field values (seeded) are built once as a neutral tree, turned
into a rosbags message and into our cyclonedds message independently, and the two
serialisations must be the same bytes; our decoder must read rosbags' bytes back to the same
message. Malformed input must raise MessageError, never another exception.
"""

from __future__ import annotations

import random
import struct
from typing import Any

import numpy as np
import pytest
import refuel_msgs_py as rm
from mcap_ros2._dynamic import generate_dynamic
from rosbags.interfaces import Nodetype

#: Types the node graph publishes or reads (DESIGN §4) plus the graph-discovery type; each must
#: be provided and is exercised with extra seeds below.
PUBLISHED = (
    "refuel_msgs/msg/AircraftState",
    "refuel_msgs/msg/DrogueState",
    "refuel_msgs/msg/GuidanceCommand",
    "refuel_msgs/msg/ActuatorCommand",
    "refuel_msgs/msg/ModeStatus",
    "refuel_msgs/msg/DockingEvent",
    "refuel_msgs/msg/SolverStatus",
    "std_msgs/msg/Header",
    "std_msgs/msg/String",
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/Point",
    "geometry_msgs/msg/Vector3",
    "geometry_msgs/msg/Quaternion",
    "geometry_msgs/msg/TransformStamped",
    "nav_msgs/msg/Odometry",
    "rosgraph_msgs/msg/Clock",
    "tf2_msgs/msg/TFMessage",
    "rmw_dds_common/msg/ParticipantEntitiesInfo",
)

TS = rm.typestore()

_INT_RANGES = {
    "int8": (-(2**7), 2**7 - 1),
    "uint8": (0, 2**8 - 1),
    "char": (0, 2**8 - 1),
    "byte": (0, 2**8 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
}
_NP_DTYPES = {
    "bool": np.bool_,
    "int8": np.int8,
    "uint8": np.uint8,
    "char": np.uint8,
    "byte": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "float32": np.float32,
    "float64": np.float64,
}
_OCTETS = frozenset({"uint8", "char", "byte"})
_ALPHABET = "abcXYZ019 _/-é€αβ𝛂"
_MAX_SEQ = 4


def _rand_float(r: random.Random, single: bool) -> float:
    pick = r.random()
    if pick < 0.05:
        x = r.choice([0.0, -0.0, float("inf"), float("-inf"), 5e-324, 1.7976931348623157e308])
    else:
        x = r.gauss(0.0, 1.0) * 10.0 ** r.randint(-6, 6)
    if single:
        return float(np.float32(x)) if abs(x) < 3e38 or not np.isfinite(x) else float("inf")
    return x


def _rand_base(r: random.Random, base: str, bound: int) -> Any:
    if base == "bool":
        return r.random() < 0.5
    if base in _INT_RANGES:
        lo, hi = _INT_RANGES[base]
        return r.choice([lo, hi]) if r.random() < 0.2 else r.randint(lo, hi)
    if base in ("float32", "float64"):
        return _rand_float(r, base == "float32")
    if base == "string":
        if bound:
            return "".join(r.choice("abcxyz_") for _ in range(r.randint(0, min(bound, 8))))
        return "".join(r.choice(_ALPHABET) for _ in range(r.randint(0, 8)))
    raise AssertionError(f"unexpected primitive {base}")


def rand_tree(r: random.Random, desc: tuple) -> Any:  # type: ignore[type-arg]
    """Neutral random value for a rosbags field descriptor (dicts, lists, scalars)."""
    kind, rest = desc
    if kind == Nodetype.BASE:
        return _rand_base(r, rest[0], rest[1])
    if kind == Nodetype.NAME:
        return {name: rand_tree(r, d) for name, d in TS.fielddefs[rest][1]}
    sub, count = rest
    longest = min(count, _MAX_SEQ) if count else _MAX_SEQ
    n = count if kind == Nodetype.ARRAY else r.randint(0, longest)
    return [rand_tree(r, sub) for _ in range(n)]


def to_rosbags(tree: Any, desc: tuple) -> Any:  # type: ignore[type-arg]
    """rosbags message (numpy arrays for primitive arrays, as rosbags expects)."""
    kind, rest = desc
    if kind == Nodetype.BASE:
        return _rosbags_byte(tree) if rest[0] == "byte" else tree
    if kind == Nodetype.NAME:
        fields = TS.fielddefs[rest][1]
        return TS.types[rest](**{n: to_rosbags(tree[n], d) for n, d in fields})
    sub, _count = rest
    if sub[0] == Nodetype.BASE and sub[1][0] == "byte":
        return np.array([_rosbags_byte(v) for v in tree], dtype=np.int8)
    if sub[0] == Nodetype.BASE and sub[1][0] != "string":
        return np.array(tree, dtype=_NP_DTYPES[sub[1][0]])
    return [to_rosbags(v, sub) for v in tree]


def _rosbags_byte(v: int) -> int:
    """rosbags holds ROS ``byte`` as a signed octet; rosidl (and we) as 0..255: same bits."""
    return v - 256 if v > 127 else v


def to_ours(tree: Any, desc: tuple) -> Any:  # type: ignore[type-arg]
    """refuel_msgs_py message built through get_class only."""
    kind, rest = desc
    if kind == Nodetype.BASE:
        return tree
    if kind == Nodetype.NAME:
        fields = TS.fielddefs[rest][1]
        return rm.get_class(rest)(**{n: to_ours(tree[n], d) for n, d in fields})
    sub = rest[0]
    if kind == Nodetype.ARRAY and sub[0] == Nodetype.BASE and sub[1][0] in _OCTETS:
        return bytes(tree)
    return [to_ours(v, sub) for v in tree]


def random_pair(ros_type: str, seed: int) -> tuple[Any, Any]:
    r = random.Random(f"{ros_type}:{seed}")
    tree = rand_tree(r, (Nodetype.NAME, ros_type))
    desc = (Nodetype.NAME, ros_type)
    return to_ours(tree, desc), to_rosbags(tree, desc)


def test_published_types_are_provided() -> None:
    missing = [t for t in PUBLISHED if t not in rm.ALL_TYPES]
    assert missing == []
    assert set(rm.ALL_TYPES) == set(TS.fielddefs)
    assert sum(t.startswith("refuel_msgs/") for t in rm.ALL_TYPES) == 7


@pytest.mark.parametrize("ros_type", rm.ALL_TYPES)
def test_bytes_equal_rosbags_and_round_trip(ros_type: str) -> None:
    seeds = range(12) if ros_type in PUBLISHED else range(3)
    for seed in seeds:
        ours, theirs = random_pair(ros_type, seed)
        data = rm.serialize(ours)
        expected = bytes(TS.serialize_cdr(theirs, ros_type))
        assert data == expected, f"{ros_type} seed {seed}"
        assert data[:4] == rm.CDR_HEADER_LE
        back = rm.deserialize(ros_type, expected)
        assert rm.serialize(back) == expected
        assert back == ours


@pytest.mark.parametrize("ros_type", PUBLISHED)
def test_big_endian_from_rosbags_decodes(ros_type: str) -> None:
    ours, theirs = random_pair(ros_type, 99)
    be = bytes(TS.serialize_cdr(theirs, ros_type, little_endian=False))
    assert be[:4] == b"\x00\x00\x00\x00"
    assert rm.serialize(rm.deserialize(ros_type, be)) == rm.serialize(ours)


@pytest.mark.parametrize("ros_type", [t for t in PUBLISHED if t.startswith("refuel_msgs/")])
def test_mcap_ros2_decodes_our_bytes_with_our_definition(ros_type: str) -> None:
    """A third implementation: mcap_ros2's dynamic decoder fed message_definition()."""
    ours, _ = random_pair(ros_type, 7)
    decode = generate_dynamic(ros_type, rm.message_definition(ros_type))[ros_type]
    decoded = decode(rm.serialize(ours))
    for name, _desc in TS.fielddefs[ros_type][1]:
        assert _plain(getattr(decoded, name)) == _plain(getattr(ours, name)), name


def _plain(v: Any) -> Any:
    """Comparable structure of a message from either decoder."""
    if isinstance(v, (bool, int, float, str)):
        return v
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    slots = getattr(type(v), "__slots__", None) or list(vars(v))
    return {k: _plain(getattr(v, k)) for k in slots if not k.startswith("_")}


def test_nan_payload_survives_round_trip() -> None:
    odom = rm.get_class("nav_msgs/msg/Odometry")()
    odom.pose.covariance = [float("nan")] * 36
    data = rm.serialize(odom)
    back = rm.deserialize("nav_msgs/msg/Odometry", data)
    assert all(np.isnan(back.pose.covariance))
    assert rm.serialize(back) == data


@pytest.mark.parametrize(
    "ros_type",
    ["refuel_msgs/msg/AircraftState", "refuel_msgs/msg/DrogueState", "std_msgs/msg/String",
     "tf2_msgs/msg/TFMessage", "rmw_dds_common/msg/ParticipantEntitiesInfo"],
)
def test_every_truncation_raises_message_error(ros_type: str) -> None:
    ours, _ = random_pair(ros_type, 3)
    if ros_type == "std_msgs/msg/String":
        ours.data = "probe"
    data = rm.serialize(ours)
    for n in range(len(data)):
        with pytest.raises(rm.MessageError):
            rm.deserialize(ros_type, data[:n])


@pytest.mark.parametrize("header", [b"\x00\x02", b"\x00\x03", b"\x00\x07", b"\x00\x0b", b"\x01\x00",
                                    b"\xff\xff"])
def test_wrong_encapsulation_raises(header: bytes) -> None:
    data = rm.serialize(rm.get_class("geometry_msgs/msg/Point")(x=1.0, y=2.0, z=3.0))
    with pytest.raises(rm.MessageError, match="encapsulation"):
        rm.deserialize("geometry_msgs/msg/Point", header + data[2:])


def test_padding_accepted_but_garbage_tail_rejected() -> None:
    data = rm.serialize(rm.get_class("std_msgs/msg/String")(data="a"))
    for pad in range(4):
        assert rm.deserialize("std_msgs/msg/String", data + b"\x00" * pad).data == "a"
    with pytest.raises(rm.MessageError, match="left after"):
        rm.deserialize("std_msgs/msg/String", data + b"\x00" * 4)


def test_invalid_utf8_and_huge_lengths_raise() -> None:
    bad_utf8 = rm.CDR_HEADER_LE + struct.pack("<I", 3) + b"\xff\xfe\x00"
    with pytest.raises(rm.MessageError):
        rm.deserialize("std_msgs/msg/String", bad_utf8)
    huge_string = rm.CDR_HEADER_LE + struct.pack("<I", 2**32 - 1) + b"ab\x00\x00"
    with pytest.raises(rm.MessageError):
        rm.deserialize("std_msgs/msg/String", huge_string)
    # TFMessage claiming 2^32-1 transforms but carrying none.
    huge_seq = rm.CDR_HEADER_LE + struct.pack("<I", 2**32 - 1)
    with pytest.raises(rm.MessageError):
        rm.deserialize("tf2_msgs/msg/TFMessage", huge_seq)


def test_unknown_type_and_non_bytes_rejected() -> None:
    with pytest.raises(ValueError, match="unknown ROS type"):
        rm.deserialize("nope_msgs/msg/Nothing", rm.CDR_HEADER_LE)
    with pytest.raises(rm.MessageError):
        rm.deserialize("std_msgs/msg/String", b"\x00\x01")


def test_serialize_rejects_values_that_do_not_fit() -> None:
    cmd = rm.get_class("refuel_msgs/msg/ActuatorCommand")(status=256)
    with pytest.raises(rm.MessageError, match="ActuatorCommand"):
        rm.serialize(cmd)
    state = rm.get_class("refuel_msgs/msg/AircraftState")(step=-1)
    with pytest.raises(rm.MessageError):
        rm.serialize(state)
    pt = rm.get_class("geometry_msgs/msg/Point")(x="one")  # type: ignore[arg-type]
    with pytest.raises(rm.MessageError):
        rm.serialize(pt)
    with pytest.raises(rm.MessageError):
        rm.serialize(object())
    with pytest.raises(rm.MessageError):
        rm.serialize(TS.types["std_msgs/msg/String"](data="rosbags object"))


def test_fixed_array_length_is_enforced() -> None:
    odom = rm.get_class("nav_msgs/msg/Odometry")()
    odom.twist.covariance = [0.0] * 35
    with pytest.raises(rm.MessageError):
        rm.serialize(odom)


def test_defaults_are_ros_defaults() -> None:
    q = rm.get_class("geometry_msgs/Quaternion")()
    assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0)
    odom = rm.get_class("nav_msgs/Odometry")()
    assert odom.pose.covariance == [0.0] * 36
    assert odom.pose.covariance is not rm.get_class("nav_msgs/Odometry")().pose.covariance
    gid = rm.get_class("rmw_dds_common/msg/Gid")()
    assert gid.data == bytes(16)
    as_list = rm.get_class("rmw_dds_common/msg/Gid")(data=list(range(16)))
    as_bytes = rm.get_class("rmw_dds_common/msg/Gid")(data=bytes(range(16)))
    assert rm.serialize(as_list) == rm.serialize(as_bytes)
    assert rm.deserialize("rmw_dds_common/msg/Gid", rm.serialize(as_list)) == as_bytes
    assert rm.get_class("refuel_msgs/msg/DrogueState")().hose_points_map_m == []
