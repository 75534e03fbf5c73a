"""Message definitions (concatenated ``ros2msg`` text) and RIHS01 hashes for bag schemas.

The message layer (``refuel_msgs_py``) is the source of truth: it knows our ``refuel_msgs`` types
and carries the real Jazzy hash of types whose ``char`` fields rosbags hashes differently
(DESIGN §2). rosbags' own Jazzy typestore is the fallback for standard types while the message
layer cannot resolve a type.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import refuel_msgs_py as msgs
from rosbags.typesys import Stores, get_typestore

#: Resolves a ROS type name (``pkg/msg/Name``) to ``(definition_text, "RIHS01_<hex>")``.
DefinitionSource = Callable[[str], tuple[str, str]]


class UnknownTypeError(LookupError):
    """No message definition is known for a ROS type."""

    def __init__(self, ros_type: str, detail: str = "") -> None:
        suffix = f": {detail}" if detail else ""
        super().__init__(f"no message definition known for type '{ros_type}'{suffix}")
        self.ros_type = ros_type


@functools.lru_cache(maxsize=1)
def _jazzy_store() -> object:
    return get_typestore(Stores.ROS2_JAZZY)


def _from_message_layer(ros_type: str) -> tuple[str, str] | None:
    try:
        definition = str(msgs.message_definition(ros_type))
        digest = str(msgs.type_hash(ros_type))
    except (LookupError, ValueError, msgs.MessageError):
        return None
    if not definition or not digest:
        return None
    return definition, digest


def _from_rosbags(ros_type: str) -> tuple[str, str] | None:
    store = _jazzy_store()
    try:
        definition, _ = store.generate_msgdef(ros_type, ros_version=2)  # type: ignore[attr-defined]
        digest = store.hash_rihs01(ros_type)  # type: ignore[attr-defined]
    except (KeyError, LookupError, ValueError):
        return None
    except Exception:  # rosbags raises TypesysError, a plain Exception subclass
        return None
    return str(definition), str(digest)


@functools.lru_cache(maxsize=512)
def default_definition(ros_type: str) -> tuple[str, str]:
    """Definition text and RIHS01 hash of ``ros_type``; raises :class:`UnknownTypeError`."""
    if not isinstance(ros_type, str) or ros_type.count("/") != 2:
        raise UnknownTypeError(str(ros_type), "expected the form pkg/msg/Name")
    for source in (_from_message_layer, _from_rosbags):
        found = source(ros_type)
        if found is not None:
            return found
    raise UnknownTypeError(ros_type)
