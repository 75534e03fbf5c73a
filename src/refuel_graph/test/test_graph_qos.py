"""QoS profiles: ROS 2 Jazzy values, conversion to Cyclone DDS, and request/offer matching.

The matching rules of :func:`refuel_graph.qos.compatible` are checked against Cyclone DDS itself:
for every pair of (reliability, durability) a real writer and reader are created and Cyclone's
matched status must agree with the function.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import replace

import pytest
from cyclonedds.qos import Policy
from refuel_graph.qos import Durability, History, Liveliness, QosProfile, Reliability
from refuel_graph.runtime import Node
from refuel_graph.testing import pick_domain_id
from refuel_msgs_py import type_hash

from refuel_graph import qos

STRING = "std_msgs/msg/String"


def test_named_profiles_are_jazzys() -> None:
    # rmw/qos_profiles.h (Jazzy) and rclcpp::ClockQoS / tf2's static broadcaster QoS.
    assert (qos.DEFAULT.reliability, qos.DEFAULT.durability, qos.DEFAULT.depth) == (
        Reliability.RELIABLE,
        Durability.VOLATILE,
        10,
    )
    assert (qos.SENSOR_DATA.reliability, qos.SENSOR_DATA.durability, qos.SENSOR_DATA.depth) == (
        Reliability.BEST_EFFORT,
        Durability.VOLATILE,
        5,
    )
    assert (qos.CLOCK.reliability, qos.CLOCK.depth) == (Reliability.BEST_EFFORT, 1)
    assert (qos.TRANSIENT_LOCAL.reliability, qos.TRANSIENT_LOCAL.durability) == (
        Reliability.RELIABLE,
        Durability.TRANSIENT_LOCAL,
    )
    assert qos.TRANSIENT_LOCAL.depth == 1
    assert qos.SERVICES_DEFAULT == qos.DEFAULT
    assert all(p.history is History.KEEP_LAST for p in qos.PROFILES.values())
    assert qos.profile("sensor_data") is qos.SENSOR_DATA
    with pytest.raises(ValueError, match="unknown QoS profile"):
        qos.profile("sensors")


def test_to_dds_carries_xcdr1_only_and_type_hash() -> None:
    th = type_hash(STRING)
    dds = qos.SENSOR_DATA.to_dds(th)
    rep = dds[Policy.DataRepresentation]
    assert rep is not None
    assert rep.use_cdrv0_representation and not rep.use_xcdrv2_representation
    user = dds[Policy.Userdata]
    assert user is not None and user.data == f"typehash={th};".encode()
    assert qos.parse_user_data(user.data) == {"typehash": th}
    assert dds[Policy.Reliability] == Policy.Reliability.BestEffort
    assert dds[Policy.History] == Policy.History.KeepLast(depth=5)
    assert dds[Policy.WriterDataLifecycle] == Policy.WriterDataLifecycle(autodispose=False)


@pytest.mark.parametrize("name", sorted(qos.PROFILES))
def test_profile_survives_dds_round_trip(name: str) -> None:
    profile = qos.PROFILES[name]
    assert QosProfile.from_dds(profile.to_dds(type_hash(STRING))) == profile


def test_durations_convert_both_ways() -> None:
    p = QosProfile(deadline_s=0.25, lifespan_s=2.0, liveliness_lease_s=1.5)
    back = QosProfile.from_dds(p.to_dds())
    assert back.deadline_s == pytest.approx(0.25)
    assert back.lifespan_s == pytest.approx(2.0)
    assert back.liveliness_lease_s == pytest.approx(1.5)
    assert qos.seconds_to_ns(math.inf) == qos.DDS_INFINITY_NS
    assert qos.ns_to_seconds(qos.DDS_INFINITY_NS) == math.inf


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"depth": 0}, "depth"),
        ({"depth": True}, "depth"),
        ({"deadline_s": -1.0}, "deadline_s"),
        ({"lifespan_s": math.nan}, "lifespan_s"),
        ({"reliability": "reliable"}, "reliability"),
    ],
)
def test_invalid_profiles_fail_naming_the_field(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ValueError, match=field):
        QosProfile(**kwargs)  # type: ignore[arg-type]


def test_bad_type_hash_is_refused() -> None:
    with pytest.raises(ValueError, match="RIHS01"):
        qos.encode_type_hash("md5_abc")


_KINDS = list(itertools.product(Reliability, Durability))


def test_compatible_agrees_with_cyclone_matching() -> None:
    """16 writer/reader pairs in one participant: Cyclone's match == compatible()."""
    domain = pick_domain_id()
    with Node("qos_matrix", [], domain_id=domain) as node:
        cases = []
        for i, ((w_rel, w_dur), (r_rel, r_dur)) in enumerate(itertools.product(_KINDS, _KINDS)):
            writer_qos = QosProfile(reliability=w_rel, durability=w_dur)
            reader_qos = QosProfile(reliability=r_rel, durability=r_dur)
            topic = f"/qos_case_{i}"
            pub = node.create_publisher(STRING, topic, writer_qos)
            sub = node.create_subscription(STRING, topic, lambda _m: None, reader_qos)
            cases.append((writer_qos, reader_qos, pub, sub))
        expected = [qos.compatible(w, r) for w, r, _, _ in cases]
        # Local matching is synchronous in Cyclone, but give it a moment anyway.
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:
            seen = [pub.matched_count() == 1 for _, _, pub, _ in cases]
            if seen == expected:
                break
            time.sleep(0.02)
        seen = [pub.matched_count() == 1 for _, _, pub, _ in cases]
        seen_r = [sub.matched_count() == 1 for _, _, _, sub in cases]
    assert seen == expected
    assert seen_r == expected
    # The two rules the issue names, spelled out.
    assert qos.compatible(qos.DEFAULT, qos.SENSOR_DATA)
    assert not qos.compatible(qos.SENSOR_DATA, qos.DEFAULT)
    # Exactly 9 of the 16 combinations match (3 x 3 on the two ordered axes).
    assert sum(expected) == 9


def test_liveliness_and_deadline_rules() -> None:
    manual = QosProfile(liveliness=Liveliness.MANUAL_BY_TOPIC)
    assert qos.compatible(manual, QosProfile())
    assert not qos.compatible(QosProfile(), manual)
    assert qos.compatible(QosProfile(deadline_s=0.1), QosProfile(deadline_s=0.2))
    assert not qos.compatible(QosProfile(deadline_s=0.2), QosProfile(deadline_s=0.1))


def test_adapted_reader_matches_every_publisher() -> None:
    offers = [qos.DEFAULT, qos.SENSOR_DATA, qos.TRANSIENT_LOCAL]
    for subset in itertools.chain.from_iterable(
        itertools.combinations(offers, k) for k in range(1, 4)
    ):
        reader = qos.adapt_to_publishers(subset)
        assert all(qos.compatible(w, reader) for w in subset)
        assert reader.history is History.KEEP_ALL
    assert qos.adapt_to_publishers([qos.TRANSIENT_LOCAL]).durability is Durability.TRANSIENT_LOCAL
    assert qos.adapt_to_publishers([qos.DEFAULT]).reliability is Reliability.RELIABLE
    assert qos.adapt_to_publishers([]).reliability is Reliability.RELIABLE


def test_a_late_transient_local_reader_gets_the_whole_run_stream() -> None:
    """qos.RUN_STREAM keeps RUN_STREAM_DEPTH samples for readers that match late: a
    transient-local reader created after 50 publishes gets all 50 (Cyclone keeps what
    DURABILITY_SERVICE's history says: without it, the last one only)."""
    from refuel_graph.executor import Executor

    domain = pick_domain_id()
    received: list[str] = []
    with Node("late_writer", [], domain_id=domain) as writer_node:
        pub = writer_node.create_publisher(STRING, "/late_stream", qos.RUN_STREAM)
        for i in range(50):  # before any reader exists
            pub.publish(pub.msg_class(data=str(i)))
        with Node("late_reader", [], domain_id=domain) as reader_node:
            reader_node.create_subscription(
                STRING, "/late_stream", lambda m: received.append(m.data),
                replace(qos.RUN_STREAM, history=History.KEEP_ALL))
            executor = Executor([reader_node])
            deadline = time.monotonic() + 10.0
            while len(received) < 50 and time.monotonic() < deadline:
                executor.spin_once(0.05)
    assert received == [str(i) for i in range(50)]
    assert qos.RUN_STREAM.to_dds()[Policy.DurabilityService] is not None
