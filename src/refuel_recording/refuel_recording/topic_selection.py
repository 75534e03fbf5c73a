"""Which discovered topics the recorder subscribes to, and with which reader QoS.

Pure functions on a :class:`refuel_graph.graph.GraphSnapshot` (no DDS calls), so the choices are
testable without a network. Like ``ros2 bag record`` (rosbag2_transport's adaptive QoS), the
reader QoS follows what the publishers offer:

* reliable only if every publisher is reliable (a reliable reader does not match a best-effort
  writer);
* transient-local only if every publisher is transient-local (then late-joined samples are
  recorded too; a transient-local reader does not match a volatile writer);
* keep-all by default (or keep-last with a deep queue), so bursts are not dropped before the
  executor takes them.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from refuel_graph.graph import EndpointInfo, GraphSnapshot
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)

from refuel_graph import qos as q

#: Topics that are never worth recording in record-all mode (ROS 2's own plumbing: rosbag2
#: excludes hidden topics and these by default).
DEFAULT_EXCLUDED_TOPICS: tuple[str, ...] = ("/rosout", "/parameter_events")
#: rmw_time_t of RMW_DURATION_INFINITE as rosbag2 writes it (sec, nsec).
_INFINITE = QosTime(sec=9223372036, nsec=854775807)
_NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class TopicPlan:
    """A topic to record: its ROS type, the reader QoS to use, and the publishers' QoS."""

    topic: str
    ros_type: str
    reader_qos: q.QosProfile
    offered: tuple[q.QosProfile, ...]


def _hidden(topic: str) -> bool:
    """ROS hides names with a token starting with an underscore (``ros2 topic list`` rule)."""
    return any(token.startswith("_") for token in topic.split("/") if token)


def reader_qos_for(
    offered: Sequence[q.QosProfile], depth: int, *, keep_all: bool = False
) -> q.QosProfile:
    """The strongest reader QoS that still matches every offered writer QoS.

    ``keep_all`` makes the reader's history unbounded: a sample a reliable writer delivered is
    never overwritten before the recorder takes it (it buffers in memory instead).
    """
    if depth < 1:
        raise ValueError(f"queue depth must be >= 1, got {depth}")
    reliable = bool(offered) and all(p.reliability is q.Reliability.RELIABLE for p in offered)
    latched = bool(offered) and all(
        p.durability is q.Durability.TRANSIENT_LOCAL for p in offered
    )
    return q.QosProfile(
        reliability=q.Reliability.RELIABLE if reliable else q.Reliability.BEST_EFFORT,
        durability=q.Durability.TRANSIENT_LOCAL if latched else q.Durability.VOLATILE,
        history=q.History.KEEP_ALL if keep_all else q.History.KEEP_LAST,
        depth=depth,
    )


def plan_topics(
    snapshot: GraphSnapshot,
    *,
    wanted: Iterable[str] | None,
    exclude: Iterable[str] = DEFAULT_EXCLUDED_TOPICS,
    already: Iterable[str] = (),
    known_type: Iterable[str] | None = None,
    ignore_gids: Iterable[bytes] = (),
    depth: int = 1000,
    keep_all: bool = False,
) -> list[TopicPlan]:
    """New topics to subscribe to, from the publishers in ``snapshot``.

    Args:
        wanted: the topics to record, or None for every topic (hidden and ``exclude`` ones
            left out in that case).
        already: topics already subscribed (skipped).
        known_type: the ROS types we can subscribe to (None: any); topics of other types skipped.
        ignore_gids: endpoint GIDs to disregard (the recorder's own readers/writers).
        depth: keep-last depth of the reader queue.
        keep_all: unbounded reader history instead (see :func:`reader_qos_for`).

    A topic whose publishers disagree on the type is skipped (ROS 2 does not allow it).
    """
    skip = set(already)
    excluded = set(exclude)
    want = None if wanted is None else set(wanted)
    types_ok = None if known_type is None else set(known_type)
    mine = set(ignore_gids)
    plans: list[TopicPlan] = []
    for topic, info in snapshot.topics().items():
        if topic in skip:
            continue
        if want is not None and topic not in want:
            continue
        if want is None and (topic in excluded or _hidden(topic)):
            continue
        pubs: list[EndpointInfo] = [p for p in info.publishers if p.gid not in mine]
        if not pubs:
            continue
        types = {p.ros_type for p in pubs}
        if len(types) != 1 or None in types:
            continue
        ros_type = next(iter(types))
        assert ros_type is not None
        if types_ok is not None and ros_type not in types_ok:
            continue
        offered = tuple(p.qos for p in pubs)
        plans.append(
            TopicPlan(topic, ros_type, reader_qos_for(offered, depth, keep_all=keep_all), offered)
        )
    return plans


def _qos_time(t_s: float) -> QosTime:
    if t_s == float("inf"):
        return _INFINITE
    ns = round(t_s * _NS_PER_S)
    return QosTime(sec=ns // _NS_PER_S, nsec=ns % _NS_PER_S)


def to_bag_qos(profile: q.QosProfile) -> Qos:
    """rosbag2 ``offered_qos_profiles`` entry for a refuel_graph QoS profile."""
    return Qos(
        history=(
            QosHistory.KEEP_ALL if profile.history is q.History.KEEP_ALL else QosHistory.KEEP_LAST
        ),
        depth=profile.depth,
        reliability=(
            QosReliability.RELIABLE
            if profile.reliability is q.Reliability.RELIABLE
            else QosReliability.BEST_EFFORT
        ),
        durability=(
            QosDurability.TRANSIENT_LOCAL
            if profile.durability is q.Durability.TRANSIENT_LOCAL
            else QosDurability.VOLATILE
        ),
        deadline=_qos_time(profile.deadline_s),
        lifespan=_qos_time(profile.lifespan_s),
        liveliness=(
            QosLiveliness.MANUAL_BY_TOPIC
            if profile.liveliness.name == "MANUAL_BY_TOPIC"
            else QosLiveliness.AUTOMATIC
        ),
        liveliness_lease_duration=_qos_time(profile.liveliness_lease_s),
        avoid_ros_namespace_conventions=False,
    )


def from_bag_qos(entries: Sequence[Qos]) -> q.QosProfile:
    """Publisher QoS for replaying a topic recorded with ``entries`` (first entry wins).

    Unknown/system-default values fall back to ROS's default profile values; an empty list
    gives the default profile (reliable, volatile, keep-last 10).
    """
    if not entries:
        return q.DEFAULT
    e = entries[0]
    depth = e.depth if e.depth >= 1 else q.DEFAULT_DEPTH
    return q.QosProfile(
        reliability=(
            q.Reliability.BEST_EFFORT
            if e.reliability is QosReliability.BEST_EFFORT
            else q.Reliability.RELIABLE
        ),
        durability=(
            q.Durability.TRANSIENT_LOCAL
            if e.durability is QosDurability.TRANSIENT_LOCAL
            else q.Durability.VOLATILE
        ),
        history=q.History.KEEP_ALL if e.history is QosHistory.KEEP_ALL else q.History.KEEP_LAST,
        depth=depth,
    )
