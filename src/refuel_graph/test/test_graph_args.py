"""``--ros-args`` parsing, ROS name expansion and remapping (rcl's rules, Jazzy)."""

from __future__ import annotations

import logging

import pytest
from refuel_graph.arguments import ArgumentError, parse_ros_args, remove_ros_args
from refuel_graph.names import (
    InvalidNameError,
    expand_topic_name,
    fully_qualified_node_name,
    normalize_namespace,
    validate_node_name,
)
from refuel_graph.runtime import Node
from refuel_graph.testing import pick_domain_id


def test_parses_every_supported_argument_and_keeps_the_rest() -> None:
    argv = [
        "--scenario", "a.yaml",
        "--ros-args",
        "--params-file", "one.yaml",
        "-p", "rate_hz:=5.0",
        "--param", "talker:message:=hi",
        "-r", "chatter:=/x",
        "--remap", "__node:=renamed",
        "-r", "__ns:=/demo",
        "--log-level", "debug",
        "--log-level", "talker:=error",
        "--disable-rosout-logs",
        "--",
        "positional",
        "--ros-args", "--params-file", "two.yaml",
    ]  # fmt: skip
    args = parse_ros_args(argv)
    assert args.params_files == ("one.yaml", "two.yaml")
    assert [(o.node, o.text) for o in args.overrides] == [
        (None, "rate_hz:=5.0"),
        ("talker", "message:=hi"),
    ]
    assert [(r.node, r.src, r.dst) for r in args.remaps] == [
        (None, "chatter", "/x"),
        (None, "__node", "renamed"),
        (None, "__ns", "/demo"),
    ]
    assert args.unparsed == ("--scenario", "a.yaml", "positional")
    assert remove_ros_args(argv) == ["--scenario", "a.yaml", "positional"]
    assert args.log_level_for("talker") == logging.ERROR
    assert args.log_level_for("listener") == logging.DEBUG
    assert args.node_name("talker") == "renamed"
    assert args.namespace("", ("talker", "renamed")) == "/demo"
    assert args.overrides_for(("talker",)) == ["rate_hz:=5.0", "message:=hi"]
    assert args.overrides_for(("listener",)) == ["rate_hz:=5.0"]


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--ros-args", "--bogus"], "unknown ROS argument"),
        (["--ros-args", "-p"], "needs a value"),
        (["--ros-args", "-p", "rate_hz=5"], "name:=value"),
        (["--ros-args", "-r", ":=x"], "empty name"),
        (["--ros-args", "-r", "a:="], "empty replacement"),
        (["--ros-args", "--log-level", "loud"], "--log-level"),
        (["--ros-args", "--params-file", "--"], "needs a value"),
    ],
)
def test_malformed_arguments_are_refused(argv: list[str], needle: str) -> None:
    with pytest.raises(ArgumentError, match=needle):
        parse_ros_args(argv)


def test_targeted_rules_apply_only_to_their_node() -> None:
    args = parse_ros_args(["--ros-args", "-r", "talker:__node:=t2", "-r", "other:odom:=/o"])
    assert args.node_name("talker") == "t2"
    assert args.node_name("listener") == "listener"
    assert args.remap_topic("odom", "talker", "/") == "/odom"
    assert args.remap_topic("odom", "other", "/") == "/o"


@pytest.mark.parametrize(
    "name, node, ns, expected",
    [
        ("odom", "ctl", "/receiver", "/receiver/odom"),
        ("odom", "ctl", "", "/odom"),
        ("/abs/odom", "ctl", "/receiver", "/abs/odom"),
        ("~/debug", "ctl", "/receiver", "/receiver/ctl/debug"),
        ("~", "ctl", "/", "/ctl"),
        ("{node}/state", "ctl", "/a/b", "/a/b/ctl/state"),
        ("x/y_2", "n", "ns", "/ns/x/y_2"),
    ],
)
def test_expand_topic_name(name: str, node: str, ns: str, expected: str) -> None:
    assert expand_topic_name(name, node, ns) == expected


@pytest.mark.parametrize("bad", ["", "2fast", "a//b", "a/", "sp ace", "/x/9"])
def test_invalid_topic_names_are_refused(bad: str) -> None:
    with pytest.raises(InvalidNameError):
        expand_topic_name(bad, "n", "/")


def test_node_names_and_namespaces() -> None:
    assert validate_node_name("sim_node") == "sim_node"
    for bad in ("", "1sim", "sim-node", "a/b"):
        with pytest.raises(InvalidNameError):
            validate_node_name(bad)
    assert normalize_namespace("") == "/"
    assert normalize_namespace("receiver") == "/receiver"
    assert fully_qualified_node_name("ctl", "/receiver") == "/receiver/ctl"
    with pytest.raises(InvalidNameError):
        normalize_namespace("/a//b")


def test_remap_compares_expanded_names() -> None:
    args = parse_ros_args(["--ros-args", "-r", "odom:=/truth/odom", "-r", "/cmd:=cmd_safe"])
    # The relative rule matches the relative name in the node's namespace...
    assert args.remap_topic("odom", "ctl", "/receiver") == "/truth/odom"
    # ...and the absolute name that it expands to.
    assert args.remap_topic("/receiver/odom", "ctl", "/receiver") == "/truth/odom"
    assert args.remap_topic("/odom", "ctl", "/receiver") == "/odom"
    # The replacement is expanded in the node's namespace too.
    assert args.remap_topic("/cmd", "ctl", "/receiver") == "/receiver/cmd_safe"


def test_first_matching_rule_wins() -> None:
    args = parse_ros_args(["--ros-args", "-r", "a:=/first", "-r", "a:=/second"])
    assert args.remap_topic("a", "n", "/") == "/first"


def test_node_applies_name_namespace_and_topic_remaps() -> None:
    argv = ["--ros-args", "-r", "__node:=ctl2", "-r", "__ns:=/rx", "-r", "odom:=/truth"]
    with Node("ctl", argv, domain_id=pick_domain_id()) as node:
        assert node.name == "ctl2"
        assert node.namespace == "/rx"
        assert node.fully_qualified_name == "/rx/ctl2"
        assert node.resolve_topic_name("odom") == "/truth"
        assert node.resolve_topic_name("state") == "/rx/state"
        pub = node.create_publisher("std_msgs/msg/String", "odom")
        assert pub.topic == "/truth"
        assert node.get_logger().name == "refuel.rx.ctl2"
