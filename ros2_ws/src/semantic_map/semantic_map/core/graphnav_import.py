"""Spot GraphNav map import: a map export folder (``graph`` + ``waypoint_snapshots/``) -> map.

Read with the ``bosdyn-api`` protobufs (``bosdyn.api.graph_nav.map_pb2``). What becomes what:

- Waypoints keep their GraphNav ids; the pose comes from the graph's anchoring
  (``seed_tform_waypoint``) when the export has one, else from chaining the edges'
  ``from_tform_to`` transforms outwards from the first waypoint (projected to the plane: x, y,
  yaw). Annotations: ``name``, ``snapshot_id``.
- Edges: both waypoints and the length of ``from_tform_to``'s translation (or
  ``annotations.cost`` when set).
- Snapshot images (``waypoint_snapshots/<snapshot id>``): JPEG images are kept as they are,
  8-bit greyscale/RGB/RGBA raw images are written as PNG, others (depth) skipped; they go to
  ``images/<waypoint id>_<camera>.<jpg|png>`` and become the waypoint's images (kind
  "snapshot").
- Landmarks: each waypoint a person named (a name that is not Spot's default ``waypoint_<n>``)
  becomes a landmark at that waypoint, id by DESIGN.md's rule in graph order, tag
  ``graphnav:waypoint`` = the waypoint id; the waypoint's snapshot images are its images too.
"""

from __future__ import annotations

import math
import os
import re
from collections import deque
from pathlib import Path
from typing import Any

from semantic_map.core.errors import MapBuildError
from semantic_map.core.ids import assign_landmark_ids
from semantic_map.core.model import Edge, ImageRef, Landmark, SemanticMap, Waypoint

__all__ = ["map_from_graphnav"]

_DEFAULT_NAME = re.compile(r"^(waypoint_\d+|default|)$")
_SAFE = re.compile(r"[^A-Za-z0-9_.-]+")


def _yaw(rotation: Any) -> float:
    """Return the rotation about z of a quaternion (projected to the plane)."""
    return math.atan2(2.0 * (rotation.w * rotation.z + rotation.x * rotation.y),
                      1.0 - 2.0 * (rotation.y * rotation.y + rotation.z * rotation.z))


def _write_snapshot_images(snapshot: Any, waypoint_id: str, folder: Path
                           ) -> tuple[ImageRef, ...]:
    """Write a snapshot's usable images into ``folder/images`` and return their references."""
    import cv2
    import numpy as np
    from bosdyn.api import image_pb2

    refs = []
    for index, response in enumerate(snapshot.images):
        image = response.shot.image
        camera = _SAFE.sub("_", response.source.name or f"camera{index}").strip("_")
        stem = f"images/{_SAFE.sub('_', waypoint_id)}_{camera or index}"
        if image.format == image_pb2.Image.FORMAT_JPEG:
            relative, data = f"{stem}.jpg", bytes(image.data)
        elif image.format == image_pb2.Image.FORMAT_RAW and image.pixel_format in (
                image_pb2.Image.PIXEL_FORMAT_GREYSCALE_U8, image_pb2.Image.PIXEL_FORMAT_RGB_U8,
                image_pb2.Image.PIXEL_FORMAT_RGBA_U8):
            channels = {image_pb2.Image.PIXEL_FORMAT_GREYSCALE_U8: 1,
                        image_pb2.Image.PIXEL_FORMAT_RGB_U8: 3,
                        image_pb2.Image.PIXEL_FORMAT_RGBA_U8: 4}[image.pixel_format]
            pixels: Any = np.frombuffer(image.data, np.uint8)
            if pixels.size != image.rows * image.cols * channels:
                continue
            pixels = pixels.reshape(image.rows, image.cols, channels)
            if channels == 3:
                pixels = cv2.cvtColor(pixels, cv2.COLOR_RGB2BGR)
            elif channels == 4:
                pixels = cv2.cvtColor(pixels, cv2.COLOR_RGBA2BGRA)
            ok, encoded = cv2.imencode(".png", pixels)
            if not ok:
                continue
            relative, data = f"{stem}.png", encoded.tobytes()
        else:
            continue
        target = folder / relative
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
        refs.append(ImageRef(relative, "snapshot"))
    return tuple(refs)


def map_from_graphnav(export: str | os.PathLike[str], output: str | os.PathLike[str] | None = None,
                      name: str | None = None) -> SemanticMap:
    """Import a GraphNav map export folder; images are written into ``output`` (a map folder).

    ``export`` holds ``graph`` and ``waypoint_snapshots/`` as Spot's map download writes them.
    Without ``output`` the snapshots are not read (no images). Raises MapBuildError naming the
    file when the export cannot be read or a waypoint cannot be placed.
    """
    from bosdyn.api.graph_nav import map_pb2
    from google.protobuf.message import DecodeError

    export = Path(export)
    graph_file = export / "graph"
    graph = map_pb2.Graph()
    try:
        graph.ParseFromString(graph_file.read_bytes())
    except (OSError, DecodeError) as error:
        raise MapBuildError(f"{graph_file}: not a readable GraphNav graph ({error}); give the "
                            "folder of a GraphNav map export") from error
    if not graph.waypoints:
        raise MapBuildError(f"{graph_file}: the graph has no waypoints")
    known = {waypoint.id for waypoint in graph.waypoints}
    neighbours: dict[str, list[tuple[str, tuple[float, float, float]]]] = {w: [] for w in known}
    edges: list[Edge] = []
    for edge in graph.edges:
        a, b = edge.id.from_waypoint, edge.id.to_waypoint
        if a not in known or b not in known:
            raise MapBuildError(f"{graph_file}: edge {a} -> {b} names an unknown waypoint")
        if a == b:
            continue
        transform = edge.from_tform_to
        x, y, yaw = transform.position.x, transform.position.y, _yaw(transform.rotation)
        neighbours[a].append((b, (x, y, yaw)))
        # The inverse transform, for walking the edge backwards.
        cos, sin = math.cos(yaw), math.sin(yaw)
        neighbours[b].append((a, (-(cos * x + sin * y), -(-sin * x + cos * y), -yaw)))
        length = math.sqrt(x * x + y * y + transform.position.z ** 2)
        if edge.annotations.HasField("cost"):
            length = edge.annotations.cost.value
        edges.append(Edge(a, b, round(length, 6)))

    poses: dict[str, tuple[float, float, float]] = {}
    anchors = {anchor.id: anchor.seed_tform_waypoint for anchor in graph.anchoring.anchors}
    if anchors and known <= set(anchors):
        for waypoint_id, pose in anchors.items():
            poses[waypoint_id] = (pose.position.x, pose.position.y, _yaw(pose.rotation))
    else:
        for start in (w.id for w in graph.waypoints):
            if start in poses:
                continue
            poses[start] = (0.0, 0.0, 0.0) if not poses else poses[start]
            queue = deque([start])
            while queue:
                current = queue.popleft()
                cx, cy, cyaw = poses[current]
                for other, (x, y, yaw) in neighbours[current]:
                    if other in poses:
                        continue
                    cos, sin = math.cos(cyaw), math.sin(cyaw)
                    poses[other] = (cx + cos * x - sin * y, cy + sin * x + cos * y,
                                    math.remainder(cyaw + yaw, 2 * math.pi))
                    queue.append(other)

    out = Path(output) if output is not None else None
    waypoints: dict[str, Waypoint] = {}
    named: list[tuple[str, str]] = []
    for waypoint in graph.waypoints:
        x, y, yaw = poses[waypoint.id]
        annotations = {"kind": "graphnav"}
        if waypoint.annotations.name:
            annotations["name"] = waypoint.annotations.name
        if waypoint.snapshot_id:
            annotations["snapshot_id"] = waypoint.snapshot_id
        images: tuple[ImageRef, ...] = ()
        snapshot_file = export / "waypoint_snapshots" / waypoint.snapshot_id
        if out is not None and waypoint.snapshot_id and snapshot_file.is_file():
            snapshot = map_pb2.WaypointSnapshot()
            try:
                snapshot.ParseFromString(snapshot_file.read_bytes())
            except DecodeError as error:
                raise MapBuildError(f"{snapshot_file}: not a readable waypoint snapshot "
                                    f"({error})") from error
            images = _write_snapshot_images(snapshot, waypoint.id, out)
        waypoints[waypoint.id] = Waypoint(waypoint.id, round(x, 6), round(y, 6), round(yaw, 6),
                                          annotations, images)
        if not _DEFAULT_NAME.match(waypoint.annotations.name):
            named.append((waypoint.id, waypoint.annotations.name))
    landmarks: dict[str, Landmark] = {}
    for (waypoint_id, landmark_name), landmark_id in zip(
            named, assign_landmark_ids(n for _, n in named), strict=True):
        waypoint = waypoints[waypoint_id]
        landmarks[landmark_id] = Landmark(landmark_id, landmark_name,
                                          {"graphnav:waypoint": waypoint_id}, waypoint.x,
                                          waypoint.y, waypoint_id, waypoint.images)
    return SemanticMap(name=name or export.name, waypoints=waypoints, edges=edges,
                       landmarks=landmarks)
