"""Maps from Lang2LTL landmark files (tags, no coordinates) with a deterministic street layout.

Lang2LTL's ``osm_landmarks/*.json`` give ``{landmark name: {OSM tag: value}}`` and no positions.
The layout of our design puts them on a square street grid:

- intersections ``i_<column>_<row>`` every ``block_length`` metres (x east, y north), joined by
  street edges; E-W streets are "1st Street", "2nd Street"..., N-S ones "A Avenue", "B Avenue"...
- each landmark gets a street waypoint ``s_<h|v>_<column>_<row>_<slot>`` on a block (up to
  ``slots_per_block`` a block, at even spacing, sides alternating) and a waypoint of its own,
  ``wp_<landmark id>``, ``spur_length`` metres beside the street, joined to it by a short spur
  edge. The landmark itself stands ``frontage`` metres further back. Since every landmark
  waypoint is a leaf, avoiding any one landmark never disconnects the map.
- blocks are filled row by row (E-W blocks of a row, then the N-S blocks above it), landmarks in
  the given order; edge lengths are the straight-line distances.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from semantic_map.core.errors import MapBuildError
from semantic_map.core.ids import assign_landmark_ids
from semantic_map.core.model import Caption, Edge, ImageRef, Landmark, SemanticMap, Waypoint

__all__ = [
    "LandmarkSpec",
    "LayoutParameters",
    "layout_map",
    "map_from_lang2ltl_json",
    "read_lang2ltl_landmarks",
]


@dataclass(frozen=True)
class LayoutParameters:
    """Distances of the street-grid layout, in metres."""

    block_length: float = 40.0
    slots_per_block: int = 3
    spur_length: float = 8.0
    frontage: float = 4.0


@dataclass(frozen=True)
class LandmarkSpec:
    """A landmark to place: its name (may be empty), tags, and what its id is made from.

    ``id_name`` is the text the id comes from when the name is empty or not the right source,
    e.g. "red bicycle" for an image-only object with no name.
    """

    name: str
    tags: dict[str, str] = field(default_factory=dict)
    id_name: str = ""
    images: tuple[ImageRef, ...] = ()
    captions: tuple[Caption, ...] = ()

    def id_source(self) -> str:
        """Return the text the landmark id is made from."""
        return self.id_name or self.name


def read_lang2ltl_landmarks(path: str | os.PathLike[str]) -> list[LandmarkSpec]:
    """Read a Lang2LTL landmark JSON (``{name: {tag: value}}``) in file order.

    Tag values are turned into strings; a name is kept as given (the id rule runs later).
    Raises MapBuildError naming the file when it is not such an object.
    """
    path = Path(path)
    try:
        with open(path, encoding="utf-8") as stream:
            document = json.load(stream)
    except (OSError, json.JSONDecodeError) as error:
        raise MapBuildError(f"{path}: cannot read a Lang2LTL landmark file ({error})") from error
    if not isinstance(document, dict):
        raise MapBuildError(f"{path}: expected an object {{name: {{tag: value}}}}")
    specs = []
    for name, tags in document.items():
        if not isinstance(tags, dict):
            raise MapBuildError(f"{path}: landmark '{name}': expected an object of OSM tags")
        specs.append(LandmarkSpec(name=name, tags={str(k): str(v) for k, v in tags.items()}))
    return specs


def _ordinal(number: int) -> str:
    suffix = "th" if 10 <= number % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(number % 10,
                                                                                     "th")
    return f"{number}{suffix}"


def _avenue(index: int) -> str:
    letters = ""
    index += 1
    while index:
        index, remainder = divmod(index - 1, 26)
        letters = chr(ord("A") + remainder) + letters
    return f"{letters} Avenue"


def _grid_size(count: int, slots_per_block: int) -> int:
    blocks_needed = max(1, math.ceil(count / slots_per_block))
    side = 2
    while 2 * side * (side - 1) < blocks_needed:
        side += 1
    return side


def layout_map(name: str, specs: Sequence[LandmarkSpec],
               parameters: LayoutParameters = LayoutParameters(), frame_id: str = "map",
               ids: Sequence[str] | None = None) -> SemanticMap:
    """Lay ``specs`` out on a street grid (see the module docstring) and return the map.

    Ids follow DESIGN.md's rule in the given order (``_2``, ``_3`` on clashes) unless ``ids``
    gives them. The same input always gives the same map.
    """
    if parameters.slots_per_block < 1 or parameters.block_length <= 0:
        raise MapBuildError("layout: slots_per_block must be >= 1 and block_length > 0")
    landmark_ids = list(ids) if ids is not None else assign_landmark_ids(
        spec.id_source() for spec in specs)
    if len(landmark_ids) != len(specs):
        raise MapBuildError("layout: give one id per landmark")
    side = _grid_size(len(specs), parameters.slots_per_block)
    block = parameters.block_length
    waypoints: dict[str, Waypoint] = {}
    edges: list[Edge] = []

    def add_waypoint(waypoint: Waypoint) -> None:
        waypoints[waypoint.id] = waypoint

    def connect(a: str, b: str) -> None:
        wa, wb = waypoints[a], waypoints[b]
        edges.append(Edge(a, b, round(math.hypot(wa.x - wb.x, wa.y - wb.y), 3)))

    for row in range(side):
        for column in range(side):
            add_waypoint(Waypoint(f"i_{column}_{row}", column * block, row * block, 0.0,
                                  {"kind": "intersection",
                                   "street": f"{_ordinal(row + 1)} Street & {_avenue(column)}"}))
    # Blocks in fill order: the E-W blocks of row r, then the N-S blocks from row r to r + 1.
    blocks: list[tuple[str, int, int]] = []
    for row in range(side):
        blocks += [("h", column, row) for column in range(side - 1)]
        if row < side - 1:
            blocks += [("v", column, row) for column in range(side)]
    landmarks: dict[str, Landmark] = {}
    slots = parameters.slots_per_block
    for block_index, (direction, column, row) in enumerate(blocks):
        members = list(range(block_index * slots, min(len(specs), (block_index + 1) * slots)))
        start = f"i_{column}_{row}"
        end = f"i_{column + 1}_{row}" if direction == "h" else f"i_{column}_{row + 1}"
        street = _ordinal(row + 1) + " Street" if direction == "h" else _avenue(column)
        dx, dy = (1.0, 0.0) if direction == "h" else (0.0, 1.0)
        previous = start
        for slot, spec_index in enumerate(members):
            spec, landmark_id = specs[spec_index], landmark_ids[spec_index]
            along = block * (slot + 1) / (slots + 1)
            sx = waypoints[start].x + dx * along
            sy = waypoints[start].y + dy * along
            street_id = f"s_{direction}_{column}_{row}_{slot}"
            add_waypoint(Waypoint(street_id, round(sx, 3), round(sy, 3), 0.0,
                                  {"kind": "street", "street": street}))
            connect(previous, street_id)
            previous = street_id
            # Left of the direction of travel on even slots, right on odd ones.
            side_sign = 1.0 if slot % 2 == 0 else -1.0
            nx, ny = -dy * side_sign, dx * side_sign
            yaw = round(math.atan2(ny, nx), 6)
            spur_id = f"wp_{landmark_id}"
            add_waypoint(Waypoint(
                spur_id, round(sx + nx * parameters.spur_length, 3),
                round(sy + ny * parameters.spur_length, 3), yaw,
                {"kind": "landmark", "landmark": landmark_id, "street": street}))
            connect(street_id, spur_id)
            back = parameters.spur_length + parameters.frontage
            landmarks[landmark_id] = Landmark(
                landmark_id, spec.name, dict(spec.tags), round(sx + nx * back, 3),
                round(sy + ny * back, 3), spur_id, spec.images, spec.captions)
        connect(previous, end)
    return SemanticMap(name=name, waypoints=waypoints, edges=edges, landmarks=landmarks,
                       frame_id=frame_id)


def map_from_lang2ltl_json(path: str | os.PathLike[str], name: str | None = None,
                           parameters: LayoutParameters = LayoutParameters()) -> SemanticMap:
    """Build a map (no images) from one Lang2LTL landmark JSON, named after the file by default."""
    specs = read_lang2ltl_landmarks(path)
    return layout_map(name or Path(path).stem, specs, parameters)
