"""Names, time helpers, message definitions and the typestore of refuel_msgs_py."""

from __future__ import annotations

import math
import random
import subprocess
import sys
from typing import Any

import pytest
import refuel_msgs_py as rm
from mcap_ros2._dynamic import generate_dynamic
from rosbags.typesys import get_types_from_msg


def test_get_class_accepts_full_and_short_names() -> None:
    full = rm.get_class("geometry_msgs/msg/PoseStamped")
    assert rm.get_class("geometry_msgs/PoseStamped") is full
    from refuel_msgs_py.gen.geometry_msgs import PoseStamped

    assert full is PoseStamped
    assert rm.ros_type_of(full()) == rm.ros_type_of(full) == "geometry_msgs/msg/PoseStamped"
    for bad in ("geometry_msgs", "geometry_msgs/msg/Nope", "a/b/c/d", "", "geometry_msgs/msg/"):
        with pytest.raises(ValueError):
            rm.get_class(bad)
    with pytest.raises(ValueError):
        rm.ros_type_of(object())


@pytest.mark.parametrize("ros_type", rm.ALL_TYPES)
def test_dds_type_names(ros_type: str) -> None:
    pkg, _msg, name = ros_type.split("/")
    dds = rm.dds_type_name(ros_type)
    assert dds == f"{pkg}::msg::dds_::{name}_"
    assert rm.get_class(ros_type).__idl_typename__ == dds
    assert rm.ros_type_from_dds_name(dds) == ros_type


def test_dds_name_examples_and_errors() -> None:
    assert (rm.dds_type_name("rmw_dds_common/msg/ParticipantEntitiesInfo")
            == "rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_")
    assert rm.dds_type_name("std_msgs/String") == "std_msgs::msg::dds_::String_"
    for bad in ("std_msgs::msg::String", "DCPSParticipant", "a::msg::dds_::B"):
        with pytest.raises(ValueError):
            rm.ros_type_from_dds_name(bad)


def test_topic_names() -> None:
    assert rm.dds_topic_name("/x") == "rt/x"
    assert rm.dds_topic_name("/receiver/actuator_cmd") == "rt/receiver/actuator_cmd"
    assert rm.ros_topic_name("rt/tf_static") == "/tf_static"
    r = random.Random(5)
    for _ in range(200):
        topic = "/" + "/".join(
            r.choice("abc_") + "".join(r.choice("xyz_019") for _ in range(r.randint(0, 5)))
            for _ in range(r.randint(1, 4))
        )
        assert rm.ros_topic_name(rm.dds_topic_name(topic)) == topic
    for bad in ("x", "/", "//x", "/x/", "/1x", "/x y", "/x-y"):
        with pytest.raises(ValueError):
            rm.dds_topic_name(bad)
    for bad in ("ros_discovery_info", "rq/x", "rt", "rt/"):
        with pytest.raises(ValueError):
            rm.ros_topic_name(bad)


def test_time_helpers() -> None:
    # builtin_interfaces/msg/Time.msg: -1.7 s is {sec: -2, nanosec: 3e8}, 1.7 s is {1, 7e8}.
    t = rm.to_time_msg(1.7)
    assert (t.sec, t.nanosec) == (1, 700_000_000)
    t = rm.to_time_msg(-1.7)
    assert (t.sec, t.nanosec) == (-2, 300_000_000)
    assert rm.ros_type_of(t) == "builtin_interfaces/msg/Time"
    r = random.Random(11)
    for _ in range(1000):
        t_s = r.uniform(-1e5, 1e5)
        msg = rm.to_time_msg(t_s)
        assert 0 <= msg.nanosec < rm.NS_PER_S
        assert abs(rm.from_time_msg(msg) - t_s) <= 0.5e-9 + 4 * math.ulp(t_s)
        assert rm.ns_from_time_msg(msg) == round(t_s * rm.NS_PER_S)
        ns = r.randint(-(2**62), 2**62) // 4
        assert rm.ns_from_time_msg(rm.time_msg_from_ns(ns)) == ns
    for bad in (math.nan, math.inf, -math.inf, 2.0**31, -(2.0**31) - 1):
        with pytest.raises(ValueError):
            rm.to_time_msg(bad)
    rm.serialize(rm.to_time_msg(2.0**31 - 1))


def test_message_definition_format_and_parse_back() -> None:
    text = rm.message_definition("refuel_msgs/msg/DrogueState")
    sep = "=" * 80 + "\nMSG: "
    assert text.startswith("std_msgs/Header header\nuint64 step\n")
    deps = [block.split("\n", 1)[0] for block in text.split(sep)[1:]]
    assert sorted(deps) == sorted(
        ["std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/Point",
         "geometry_msgs/Vector3"]
    )
    own = text.split(sep)[0]
    parsed = get_types_from_msg(own, "refuel_msgs/msg/DrogueState")["refuel_msgs/msg/DrogueState"]
    assert parsed == rm.typestore().fielddefs["refuel_msgs/msg/DrogueState"]
    with_consts = rm.message_definition("refuel_msgs/ActuatorCommand")
    assert "uint8 STATUS_FALLBACK_LQR=2" in with_consts
    # Every provided type's definition is usable by mcap_ros2 (what Foxglove-style readers do).
    for ros_type in rm.ALL_TYPES:
        decode = generate_dynamic(ros_type, rm.message_definition(ros_type))[ros_type]
        decode(rm.serialize(rm.get_class(ros_type)()))


def test_typestore_has_jazzy_and_ours_and_reads_our_bytes() -> None:
    store = rm.typestore()
    assert store is rm.typestore()
    assert set(rm.ALL_TYPES) <= set(store.fielddefs)
    assert len(rm.ALL_TYPES) >= 169
    cmd = rm.get_class("refuel_msgs/msg/ActuatorCommand")(
        step=42, elevator_rad=-0.1, source="ampc", saturated=True,
        status=rm.get_class("refuel_msgs/msg/ActuatorCommand").STATUS_FALLBACK_LQR,
    )
    decoded: Any = store.deserialize_cdr(rm.serialize(cmd), "refuel_msgs/msg/ActuatorCommand")
    assert (decoded.step, decoded.elevator_rad, decoded.source, decoded.saturated,
            decoded.status) == (42, -0.1, "ampc", True, 2)


def test_generation_is_importable_without_source_tree() -> None:
    """The package reads no .msg file at run time (works from an installed wheel)."""
    code = (
        "import builtins, refuel_msgs_py as rm\n"
        "real_open = builtins.open\n"
        "def guarded(f, *a, **k):\n"
        "    assert not str(f).endswith('.msg'), f\n"
        "    return real_open(f, *a, **k)\n"
        "builtins.open = guarded\n"
        "rm.typestore(); rm.type_hash('refuel_msgs/msg/SolverStatus')\n"
        "rm.message_definition('refuel_msgs/msg/AircraftState')\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.strip() == "ok"


def test_every_class_builds_dds_type_information_and_defaults_to_xcdr1() -> None:
    """What a cyclonedds Topic needs: the XTypes type information, and plain CDR by default."""
    for ros_type in rm.ALL_TYPES:
        idl = rm.get_class(ros_type).__idl__
        idl.populate()
        assert idl.default_version == 1, ros_type
        info = idl.get_type_info()
        assert info is not None, ros_type
        assert idl.get_type_mapping() is not None, ros_type
