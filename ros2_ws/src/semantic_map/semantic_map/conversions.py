"""The one place where semantic_map core types meet lang2ltl2_msgs messages.

Images travel as ``sensor_msgs/CompressedImage``: ``format`` is "png" or "jpeg" (from the file
suffix), ``data`` the file's bytes, and ``header.frame_id`` carries ``"<kind>:<path>"``, the
image's kind ("storefront", "object", "snapshot") and its path relative to the map folder, so a
received map names the same files. With ``include_images=False`` each image is still listed (kind,
path and format) with empty ``data``. Waypoint yaw travels as a quaternion about z and comes back
rounded to 1e-9 rad (equal for yaws in (-2 pi, 2 pi] with at most 9 decimals, as our maps have).
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import KeyValue
from geometry_msgs.msg import Point, Pose, Quaternion
from lang2ltl2_msgs.msg import Edge as EdgeMsg
from lang2ltl2_msgs.msg import Landmark as LandmarkMsg
from lang2ltl2_msgs.msg import SemanticMap as SemanticMapMsg
from lang2ltl2_msgs.msg import Waypoint as WaypointMsg
from sensor_msgs.msg import CompressedImage

from semantic_map.core.errors import MapError
from semantic_map.core.model import Caption, Edge, ImageRef, Landmark, SemanticMap, Waypoint
from semantic_map.core.storage import image_format

__all__ = ["images_from_msg", "map_from_msg", "map_to_msg"]


def _key_values(values: dict[str, str]) -> list[KeyValue]:
    return [KeyValue(key=key, value=value) for key, value in values.items()]


def _image_msg(image: ImageRef, stamp: Time, map_folder: Path | None, include: bool
               ) -> CompressedImage:
    message = CompressedImage()
    message.header.stamp = stamp
    message.header.frame_id = f"{image.kind}:{image.path}"
    message.format = image_format(image.path) or "png"
    if include:
        if map_folder is None:
            raise MapError(image.path, "images", "map_to_msg needs map_folder to read image "
                           "bytes; pass it or include_images=False")
        message.data = (map_folder / image.path).read_bytes()
    return message


def map_to_msg(semantic_map: SemanticMap, stamp: Time | None = None,
               include_images: bool = True, map_folder: str | os.PathLike[str] | None = None,
               landmark_ids: Sequence[str] | None = None) -> SemanticMapMsg:
    """Return the ``lang2ltl2_msgs/SemanticMap`` of a map.

    ``map_folder`` is where the image files are (needed when ``include_images``);
    ``landmark_ids`` keeps only those landmarks (all when None or empty; waypoints and edges
    always all); an unknown id raises MapError.
    """
    stamp = stamp if stamp is not None else Time()
    folder = Path(map_folder) if map_folder is not None else None
    message = SemanticMapMsg()
    message.header.stamp = stamp
    message.header.frame_id = semantic_map.frame_id
    message.name = semantic_map.name
    for waypoint in semantic_map.waypoints.values():
        pose = Pose()
        pose.position = Point(x=float(waypoint.x), y=float(waypoint.y), z=0.0)
        pose.orientation = Quaternion(x=0.0, y=0.0, z=math.sin(waypoint.yaw / 2.0),
                                      w=math.cos(waypoint.yaw / 2.0))
        message.waypoints.append(WaypointMsg(
            id=waypoint.id, pose=pose, annotations=_key_values(waypoint.annotations),
            images=[_image_msg(i, stamp, folder, include_images) for i in waypoint.images]))
    message.edges = [EdgeMsg(from_id=edge.a, to_id=edge.b, length=float(edge.length))
                     for edge in semantic_map.edges]
    selected: Iterable[Landmark] = semantic_map.landmarks.values()
    if landmark_ids:
        unknown = [i for i in landmark_ids if i not in semantic_map.landmarks]
        if unknown:
            raise MapError(semantic_map.name, "landmark_ids", "unknown landmark ids: "
                           + ", ".join(unknown))
        selected = [semantic_map.landmarks[i] for i in landmark_ids]
    for landmark in selected:
        message.landmarks.append(LandmarkMsg(
            id=landmark.id, name=landmark.name, tags=_key_values(landmark.tags),
            position=Point(x=float(landmark.x), y=float(landmark.y), z=0.0),
            waypoint_id=landmark.waypoint_id,
            captions=[caption.text for caption in landmark.captions],
            caption_sources=[caption.source for caption in landmark.captions],
            images=[_image_msg(i, stamp, folder, include_images) for i in landmark.images]))
    return message


def _image_ref(message: CompressedImage) -> ImageRef:
    kind, separator, path = message.header.frame_id.partition(":")
    if not separator:
        # A CompressedImage from elsewhere: no kind, no path; name it by its format.
        return ImageRef(path="", kind="snapshot")
    return ImageRef(path=path, kind=kind)


def _yaw(orientation: Quaternion) -> float:
    # No normalization: 2 * atan2 returns any yaw in (-2 pi, 2 pi] as it was sent, so a map whose
    # yaws have at most 9 decimals comes back equal.
    return round(2.0 * math.atan2(orientation.z, orientation.w), 9)


def images_from_msg(message: SemanticMapMsg) -> dict[str, bytes]:
    """Return the image bytes a map message carries, by path relative to the map folder."""
    found: dict[str, bytes] = {}
    images = [i for w in message.waypoints for i in w.images]
    images += [i for lm in message.landmarks for i in lm.images]
    for image in images:
        reference = _image_ref(image)
        if reference.path and len(image.data):
            found[reference.path] = bytes(image.data)
    return found


def map_from_msg(message: SemanticMapMsg, image_folder: str | os.PathLike[str] | None = None
                 ) -> SemanticMap:
    """Return the SemanticMap a ``lang2ltl2_msgs/SemanticMap`` holds.

    Image bytes are not kept in the map (its ImageRefs name files): when ``image_folder`` is
    given, the images the message carries are written there under their paths, so that
    ``save_map(result, image_folder)`` makes a loadable map folder; :func:`images_from_msg` gives
    the bytes without writing. A path that would leave the folder raises MapError.
    """
    waypoints = {
        w.id: Waypoint(id=w.id, x=w.pose.position.x, y=w.pose.position.y,
                       yaw=_yaw(w.pose.orientation),
                       annotations={kv.key: kv.value for kv in w.annotations},
                       images=tuple(_image_ref(i) for i in w.images))
        for w in message.waypoints
    }
    edges = [Edge(e.from_id, e.to_id, e.length) for e in message.edges]
    landmarks = {}
    for lm in message.landmarks:
        captions = tuple(Caption(text, source) for text, source in
                         zip(lm.captions, lm.caption_sources, strict=False))
        landmarks[lm.id] = Landmark(
            id=lm.id, name=lm.name, tags={kv.key: kv.value for kv in lm.tags},
            x=lm.position.x, y=lm.position.y, waypoint_id=lm.waypoint_id,
            images=tuple(_image_ref(i) for i in lm.images), captions=captions)
    if image_folder is not None:
        folder = Path(image_folder).resolve()
        for relative, data in images_from_msg(message).items():
            target = (folder / relative).resolve()
            if os.path.isabs(relative) or not target.is_relative_to(folder):
                raise MapError(relative, "images", "image path leaves the map folder")
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
    return SemanticMap(name=message.name, waypoints=waypoints, edges=edges, landmarks=landmarks,
                       frame_id=message.header.frame_id or "map")
