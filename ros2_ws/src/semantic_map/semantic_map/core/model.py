"""Types of a GraphNav-style semantic map: waypoints, edges, landmarks, images, captions.

These dataclasses are the one in-memory form of a map. Every other part of the workspace
(loaders, importers, the map server, grounding, planning) reads and writes these types.
Positions are metres in the map frame (x east, y north); yaw is radians counter-clockwise
from +x.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["Caption", "Edge", "ImageRef", "Landmark", "SemanticMap", "Waypoint"]


@dataclass(frozen=True)
class ImageRef:
    """An image file of the map, relative to the map folder (e.g. ``images/lm_cafe_0.png``)."""

    path: str
    #: What the image shows, in the map's own words: "storefront", "object", "snapshot".
    kind: str = "snapshot"


@dataclass(frozen=True)
class Caption:
    """A sentence describing a landmark's image, with where it came from."""

    text: str
    #: Who wrote it: "rendered" (the city builder that drew the image), "ocr", "remote:<model>".
    source: str


@dataclass(frozen=True)
class Waypoint:
    """A node of the waypoint graph."""

    id: str
    x: float
    y: float
    yaw: float = 0.0
    annotations: dict[str, str] = field(default_factory=dict)
    images: tuple[ImageRef, ...] = ()


@dataclass(frozen=True)
class Edge:
    """An undirected traversable edge; ``length`` is the traversal cost in metres."""

    a: str
    b: str
    length: float


@dataclass(frozen=True)
class Landmark:
    """A landmark: OSM-style tags, a position, the waypoint where its proposition holds."""

    id: str
    name: str
    tags: dict[str, str]
    x: float
    y: float
    waypoint_id: str
    images: tuple[ImageRef, ...] = ()
    captions: tuple[Caption, ...] = ()

    def text(self) -> str:
        """Return the landmark's text for embedding: name, OSM tags, and captions."""
        parts = [self.name] if self.name else []
        parts += [f"{key}: {value}" for key, value in sorted(self.tags.items()) if key != "name"]
        parts += [caption.text for caption in self.captions]
        return "; ".join(parts)


@dataclass
class SemanticMap:
    """A whole map: the waypoint graph and the landmarks on it."""

    name: str
    waypoints: dict[str, Waypoint]
    edges: list[Edge]
    landmarks: dict[str, Landmark]
    frame_id: str = "map"

    def labels(self) -> dict[str, frozenset[str]]:
        """Return, for every waypoint id, the landmark ids (propositions) true there."""
        found: dict[str, set[str]] = {waypoint_id: set() for waypoint_id in self.waypoints}
        for landmark in self.landmarks.values():
            found.setdefault(landmark.waypoint_id, set()).add(landmark.id)
        return {waypoint_id: frozenset(ids) for waypoint_id, ids in found.items()}

    def distance(self, a: str, b: str) -> float:
        """Return the straight-line distance between two waypoints in metres."""
        wa, wb = self.waypoints[a], self.waypoints[b]
        return math.hypot(wa.x - wb.x, wa.y - wb.y)
