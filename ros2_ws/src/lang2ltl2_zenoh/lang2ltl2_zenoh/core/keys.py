"""Key expressions of the project: ``lang2ltl2/<namespace>/<name>``, and the allow-lists.

A ROS namespace ``/spot1`` (or ``spot1``) becomes the key chunk ``spot1``; a graph without a
namespace uses ``lang2ltl2/<name>``. Only the names of
:data:`lang2ltl2_zenoh.names.CROSSING_TOPICS` and ``CROSSING_SERVICES`` get keys.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from lang2ltl2_zenoh.core.errors import BridgeConfigError
from lang2ltl2_zenoh.names import (
    BRIDGE_LIVELINESS_NAME,
    CROSSING_SERVICES,
    CROSSING_TOPICS,
    KEY_PREFIX,
)

__all__ = ["check_topics", "key_expression", "liveliness_key", "namespace_chunks"]

_NAMESPACE = re.compile(r"[A-Za-z][A-Za-z0-9_]*(/[A-Za-z][A-Za-z0-9_]*)*")


def namespace_chunks(namespace: str) -> list[str]:
    """Return the key chunks of a ROS namespace (``"/spot1"`` -> ``["spot1"]``, ``""`` -> [])."""
    name = namespace.strip().strip("/")
    if not name:
        return []
    if not _NAMESPACE.fullmatch(name):
        raise BridgeConfigError(
            f"namespace {namespace!r} is not a ROS namespace; use letters, digits and "
            "underscores, starting with a letter (e.g. spot1)")
    return name.split("/")


def key_expression(namespace: str, name: str) -> str:
    """Return the key of an allow-listed topic or service under ``namespace``."""
    if name not in CROSSING_TOPICS and name not in CROSSING_SERVICES:
        raise BridgeConfigError(
            f"{name!r} is not on the bridge's allow-list; only "
            f"{', '.join([*CROSSING_TOPICS, *CROSSING_SERVICES])} cross between ROS and zenoh")
    return "/".join([KEY_PREFIX, *namespace_chunks(namespace), name])


def liveliness_key(namespace: str) -> str:
    """Return the liveliness token key of the bridge serving ``namespace``."""
    return "/".join([KEY_PREFIX, *namespace_chunks(namespace), BRIDGE_LIVELINESS_NAME])


def check_topics(names: str | Iterable[str], what: str) -> list[str]:
    """Return the topic names of a comma-separated list, each checked against the allow-list."""
    items = names.split(",") if isinstance(names, str) else list(names)
    topics = [item.strip().strip("/") for item in items if item.strip()]
    unknown = [topic for topic in topics if topic not in CROSSING_TOPICS]
    if unknown:
        raise BridgeConfigError(
            f"{what} names {', '.join(map(repr, unknown))}, not on the bridge's allow-list; "
            f"only {', '.join(CROSSING_TOPICS)} may cross")
    if len(set(topics)) != len(topics):
        raise BridgeConfigError(f"{what} names a topic twice: {', '.join(topics)}")
    return topics
