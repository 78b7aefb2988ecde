"""Decode the project's rosbag2 MCAP bags without ROS (rosbags), for the regression tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

ROOT = Path(__file__).resolve().parents[1]
MSG_DIR = ROOT / "ros2_ws" / "src" / "lang2ltl2_msgs" / "msg"


def typestore() -> Any:
    """Return a Jazzy typestore that also knows lang2ltl2_msgs (from the .msg files)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict[str, Any] = {}
    for path in sorted(MSG_DIR.glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"lang2ltl2_msgs/msg/{path.stem}"))
    store.register(types)
    return store


def read_bag(folder: Path, topics: list[str] | None = None) -> list[tuple[str, int, Any]]:
    """Return (topic, log time ns, decoded message) for every message, in log-time order."""
    with AnyReader([folder], default_typestore=typestore()) as reader:
        connections = [c for c in reader.connections if topics is None or c.topic in topics]
        return [(connection.topic, timestamp, reader.deserialize(raw, connection.msgtype))
                for connection, timestamp, raw in reader.messages(connections=connections)]
