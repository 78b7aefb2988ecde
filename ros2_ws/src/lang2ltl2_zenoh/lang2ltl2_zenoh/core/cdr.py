"""CDR payloads without ROS: encode and decode the carried interfaces with rosbags.

What crosses zenoh is exactly what ROS 2 puts on the wire and rosbag2 stores: the CDR
serialization of the message (``rclpy.serialization.serialize_message`` on the ROS side). This
module reads and writes the same bytes with rosbags' pure-Python typestore (ROS 2 Jazzy's
standard types plus lang2ltl2_msgs, registered from the installed .msg/.srv files), so the
command-line client and any other ROS-free program speak the bridge's format, and a payload
the bridge sends can be checked by a rosbag-compatible decoder.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

__all__ = ["decode", "encode", "interface_folder", "typestore"]


def interface_folder(package: str = "lang2ltl2_msgs") -> Path:
    """Return the installed share folder of an interface package (its msg/ and srv/)."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory(package))


@functools.lru_cache(maxsize=1)
def typestore() -> Any:
    """Return a rosbags typestore of ROS 2 Jazzy that also knows lang2ltl2_msgs.

    Services are registered as their two halves, ``<pkg>/srv/<Name>_Request`` and
    ``_Response``, the names ROS 2 gives them.
    """
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    share = interface_folder()
    types: dict[str, Any] = {}
    for path in sorted((share / "msg").glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(encoding="utf-8"),
                                        f"lang2ltl2_msgs/msg/{path.stem}"))
    for path in sorted((share / "srv").glob("*.srv")):
        request, _, response = path.read_text(encoding="utf-8").partition("\n---")
        for text, half in ((request, "Request"), (response.partition("\n")[2], "Response")):
            # rosbags files a definition under <pkg>/<kind>/msg/<name>; take its one entry.
            (definition,) = get_types_from_msg(text, f"lang2ltl2_msgs/{path.stem}_{half}").values()
            types[f"lang2ltl2_msgs/srv/{path.stem}_{half}"] = definition
    store.register(types)
    return store


def decode(payload: bytes, type_name: str) -> Any:
    """Return the message of a CDR payload (``type_name`` like ``lang2ltl2_msgs/msg/Plan``).

    Raises ValueError naming the type when the bytes are not a CDR message of that type.
    """
    try:
        return typestore().deserialize_cdr(bytes(payload), type_name)
    except Exception as error:  # rosbags raises several kinds on malformed input
        raise ValueError(
            f"payload of {len(payload)} bytes is not a CDR {type_name} ({error})") from None


def encode(message: Any, type_name: str) -> bytes:
    """Return the CDR payload of a rosbags message object of ``type_name``."""
    return bytes(typestore().serialize_cdr(message, type_name))


def new(type_name: str, **fields: Any) -> Any:
    """Return a rosbags message of ``type_name`` with the given fields."""
    return typestore().types[type_name](**fields)
