"""Maps of real places: landmarks at their true positions on a walkable waypoint lattice.

Input: a landmark file ``{landmark name: {"lat": deg, "long": deg, OSM tag: value...}}`` (WGS 84,
as in ``data/osm_real/``). What becomes what:

- Positions: metres east (x) and north (y) of the centroid (mean latitude and longitude) of the
  file's positioned landmarks, equirectangular projection on the mean Earth radius (as
  :mod:`semantic_map.core.osm_import`; good to well under a metre over a few hundred metres),
  frame ``map``, rounded to the millimetre. Each landmark stands at its true position.
- Tags: every key but ``lat`` and ``long``, values as strings. ``lat``/``long`` are kept, as the
  file writes them, in the annotations of the landmark's waypoint.
- A landmark with neither ``lat`` nor ``long`` has no position: it is left out with a logged
  warning and named in the :class:`BuildReport`, never placed somewhere invented. One with only
  one of them, a value that is not a finite number of degrees, an empty or unreadable file, or a
  file with no positioned landmark raise MapBuildError naming the file and the landmark.
- Waypoint graph: the files carry no street geometry, so the walkable space is modelled as
  open ground, a square lattice of street waypoints ``g_<column>_<row>`` every
  ``spacing`` metres (at whole multiples of it from the centroid), covering the bounding box
  of all landmarks plus ``margin`` metres on each side. Each lattice waypoint is joined to its
  eight neighbours (the four along the axes and the four diagonals, so a shortest path is within
  8% of the straight line); edge lengths are straight-line metres. Buildings are not obstacles.
- Each landmark gets a waypoint of its own, ``wp_<landmark id>``, at the landmark, joined by one
  spur edge to the nearest lattice waypoint (at most ``spacing / sqrt 2`` away; a tie goes to
  the eastern or northern one). Landmark waypoints are leaves, so a route never passes through a
  landmark it does not mean to visit, and avoiding any one landmark never disconnects the map.
- The robot's start, the map's first waypoint, is the lattice waypoint on the south edge
  nearest to x = 0 (south of the middle of the area), annotated ``start: yes``.
- Cities (``REAL_CITIES``): ``auckland`` (32 of its 33 landmarks have positions) gives every
  second storefront-like landmark a rendered storefront image, as :mod:`semantic_map.core.cities`
  does; ``blackstone`` (6 landmarks) adds the image-only objects of the paper's scene there
  (``BLACKSTONE_OBJECTS``: chairs, cars, bicycle racks) at fixed offsets in metres from named
  landmarks (invented positions, documented there), each with a rendered image. The same call
  gives the same map, byte for byte.
- What the images show stays in the pixels, as in the other cities: an image-only object has
  no name, no tags and no caption (its id, e.g. ``red_chair``, is only a proposition name), and
  no landmark gets a caption from the builder. Captions come from the pixels afterwards
  (``lang2ltl2 map build`` runs the offline captioners, :mod:`semantic_map.core.captioning`).
  What the builder drew is its own record, :func:`real_drawn_facts` (also through
  :func:`semantic_map.core.cities.drawn_facts`), never part of the map.
"""

from __future__ import annotations

import json
import logging
import math
import os
import shutil
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from semantic_map.core.city_assets import ATTRIBUTION_FILE, has_storefront
from semantic_map.core.errors import MapBuildError
from semantic_map.core.ids import assign_landmark_ids
from semantic_map.core.lang2ltl_layout import LandmarkSpec
from semantic_map.core.model import Edge, Landmark, SemanticMap, Waypoint
from semantic_map.core.osm_import import EARTH_RADIUS
from semantic_map.core.paths import osm_real_data_folder
from semantic_map.core.render_images import (
    OBJECT_KINDS,
    DrawnFacts,
    facade_colour_for,
    save_drawn_image,
)
from semantic_map.core.storage import save_map

__all__ = [
    "BLACKSTONE_OBJECTS",
    "REAL_CITIES",
    "BuildReport",
    "LatticeParameters",
    "PlacedObject",
    "PositionedLandmark",
    "RealCityBuild",
    "RealCitySpec",
    "RealLandmarkFile",
    "build_real_city",
    "lattice_map",
    "map_from_real_json",
    "read_real_landmarks",
    "real_drawn_facts",
]

_LOGGER = logging.getLogger(__name__)
#: Reading the record repeats the build's reading of the file: its warnings were given then.
_RECORD_LOGGER = logging.getLogger(f"{__name__}.record")
_RECORD_LOGGER.setLevel(logging.ERROR)
#: Past this many lattice waypoints the landmarks are too far apart for one lattice map.
MAX_LATTICE_WAYPOINTS = 20_000

REAL_ATTRIBUTION = """# Attribution

Landmark names, tags and positions: OpenStreetMap data, (c) OpenStreetMap contributors, licensed
under the Open Database License (ODbL) 1.0 (https://www.openstreetmap.org/copyright), as compiled
by the Lang2LTL-2 authors (Liu, Shah, Konidaris, Tellex, Paulius), file: {source}.
Positions: the landmarks' true positions, in metres east and north of latitude {lat0!r},
longitude {lon0!r} (equirectangular projection).
Waypoint lattice, images{objects}: generated by the Lang2LTL-2 semantic_map
builder (not real places).
"""


@dataclass(frozen=True)
class LatticeParameters:
    """Distances of the waypoint lattice, in metres."""

    spacing: float = 5.0
    margin: float = 10.0


@dataclass(frozen=True)
class PositionedLandmark:
    """A landmark of a real-coordinate file: name, OSM tags (no lat/long), degrees."""

    name: str
    tags: dict[str, str]
    lat: float
    long: float


@dataclass(frozen=True)
class RealLandmarkFile:
    """What a real-coordinate landmark file holds: the positioned landmarks and the rest."""

    path: Path
    landmarks: tuple[PositionedLandmark, ...]
    #: Names of the landmarks left out for having no position, in file order.
    skipped: tuple[str, ...]


@dataclass(frozen=True)
class PlacedObject:
    """An image-only object placed ``east``/``north`` metres from the landmark named ``anchor``."""

    kind: str
    colour: str
    anchor: str
    east: float
    north: float


@dataclass(frozen=True)
class RealCitySpec:
    """How one real city is made: its source file, storefront images, image-only objects."""

    source: str
    storefront_images: bool
    objects: tuple[PlacedObject, ...] = ()


@dataclass(frozen=True)
class BuildReport:
    """What a real-position build did: landmarks read, placed and left out, objects added."""

    source: str
    landmarks_in_file: int
    placed: int
    skipped: tuple[str, ...] = ()
    objects: int = 0

    def summary(self) -> str:
        """Return one line for a person: counts and the names left out."""
        text = f"{self.source}: {self.placed} of {self.landmarks_in_file} landmarks placed"
        if self.objects:
            text += f", {self.objects} image-only objects added"
        if self.skipped:
            text += f"; left out (no position): {', '.join(self.skipped)}"
        return text


@dataclass(frozen=True)
class RealCityBuild:
    """A built real city: the saved map and the build report."""

    semantic_map: SemanticMap
    report: BuildReport


#: The paper's Blackstone scene adds objects seen only in images. Their positions are ours
#: (the data has none): chairs 3 m south of restaurant fronts (outdoor seating), cars 15 m south
#: of the row (the parking lot), bicycle racks 4 m beyond each end of the row.
BLACKSTONE_OBJECTS: tuple[PlacedObject, ...] = (
    PlacedObject("chair", "red", "Rasoi", 0.0, -3.0),
    PlacedObject("chair", "green", "Garden Grille Cafe", 0.0, -3.0),
    PlacedObject("chair", "blue", "Wildflour", 0.0, -3.0),
    PlacedObject("car", "blue", "Antonio's", 0.0, -15.0),
    PlacedObject("car", "white", "Moon Star", 0.0, -15.0),
    PlacedObject("car", "red", "Wildflour", 0.0, -15.0),
    PlacedObject("bicycle_rack", "grey", "Marigold Dental Studio", -4.0, 0.0),
    PlacedObject("bicycle_rack", "black", "Wildflour", 4.0, 0.0),
)

REAL_CITIES: dict[str, RealCitySpec] = {
    "auckland": RealCitySpec("auckland.json", storefront_images=True),
    "blackstone": RealCitySpec("blackstone.json", storefront_images=False,
                               objects=BLACKSTONE_OBJECTS),
}


def _degrees(path: Path, name: str, key: str, value: Any, limit: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MapBuildError(f"{path}: landmark '{name}': '{key}' must be a number of degrees, "
                            f"got {value!r}")
    number = float(value)
    if not math.isfinite(number) or abs(number) > limit:
        raise MapBuildError(f"{path}: landmark '{name}': '{key}' {value!r} is outside "
                            f"[-{limit:g}, {limit:g}] degrees")
    return number


def read_real_landmarks(path: str | os.PathLike[str],
                        logger: logging.Logger | None = None) -> RealLandmarkFile:
    """Read a real-coordinate landmark file (``{name: {lat, long, tag: value}}``) in file order.

    A landmark with neither ``lat`` nor ``long`` is left out and a warning logged on ``logger``
    (this module's logger by default). Raises MapBuildError naming the file (and the landmark)
    when the file is empty or not such an object, a landmark has one of lat/long only or a value
    that is not a finite number of degrees, or no landmark has a position.
    """
    path = Path(path)
    log = logger or _LOGGER
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise MapBuildError(f"{path}: cannot read the landmark file ({error})") from error
    if not text.strip():
        raise MapBuildError(f"{path}: the file is empty; expected a JSON object "
                            '{name: {"lat": deg, "long": deg, tag: value}}')
    try:
        document = json.loads(text)
    except json.JSONDecodeError as error:
        raise MapBuildError(f"{path}: not valid JSON ({error})") from error
    if not isinstance(document, dict) or not document:
        raise MapBuildError(f"{path}: expected a non-empty JSON object "
                            '{name: {"lat": deg, "long": deg, tag: value}}')
    landmarks: list[PositionedLandmark] = []
    skipped: list[str] = []
    for name, entry in document.items():
        if not isinstance(entry, dict):
            raise MapBuildError(f"{path}: landmark '{name}': expected an object with 'lat', "
                                "'long' and OSM tags")
        has_lat, has_long = "lat" in entry, "long" in entry
        if not has_lat and not has_long:
            log.warning("%s: landmark '%s' has no position (no lat/long); left out of the map",
                        path, name)
            skipped.append(name)
            continue
        if has_lat != has_long:
            present, missing = ("lat", "long") if has_lat else ("long", "lat")
            raise MapBuildError(f"{path}: landmark '{name}': has '{present}' but no "
                                f"'{missing}'; give both (degrees) or neither (it is then "
                                "left out)")
        lat = _degrees(path, name, "lat", entry["lat"], 90.0)
        long = _degrees(path, name, "long", entry["long"], 180.0)
        tags = {str(key): str(value) for key, value in entry.items()
                if key not in ("lat", "long")}
        landmarks.append(PositionedLandmark(name, tags, lat, long))
    if not landmarks:
        raise MapBuildError(f"{path}: no landmark has a position ('lat' and 'long'); "
                            f"left out: {', '.join(skipped)}")
    return RealLandmarkFile(path, tuple(landmarks), tuple(skipped))


def _origin(landmarks: Sequence[PositionedLandmark]) -> tuple[float, float]:
    lat0 = sum(landmark.lat for landmark in landmarks) / len(landmarks)
    lon0 = sum(landmark.long for landmark in landmarks) / len(landmarks)
    return lat0, lon0


def _projector(lat0: float, lon0: float) -> Callable[[float, float], tuple[float, float]]:
    scale_x = math.radians(1.0) * EARTH_RADIUS * math.cos(math.radians(lat0))
    scale_y = math.radians(1.0) * EARTH_RADIUS

    def project(lat: float, long: float) -> tuple[float, float]:
        return (long - lon0) * scale_x, (lat - lat0) * scale_y

    return project


@dataclass(frozen=True)
class _Placed:
    spec: LandmarkSpec
    x: float
    y: float
    annotations: dict[str, str] = field(default_factory=dict)


def lattice_map(name: str, placed: Sequence[tuple[LandmarkSpec, float, float, dict[str, str]]],
                ids: Sequence[str], parameters: LatticeParameters = LatticeParameters(),
                frame_id: str = "map") -> SemanticMap:
    """Put landmarks at given positions on a waypoint lattice (see the module docstring).

    ``placed`` holds, per landmark, its spec, x and y in metres and extra annotations for its
    waypoint; ``ids`` one landmark id each. The same input always gives the same map.
    """
    if parameters.spacing <= 0 or parameters.margin < 0:
        raise MapBuildError("lattice: spacing must be > 0 and margin >= 0")
    if len(ids) != len(placed) or not placed:
        raise MapBuildError("lattice: give at least one landmark and one id per landmark")
    spacing = parameters.spacing
    xs = [x for _, x, _, _ in placed]
    ys = [y for _, _, y, _ in placed]
    first_column = math.floor((min(xs) - parameters.margin) / spacing)
    last_column = math.ceil((max(xs) + parameters.margin) / spacing)
    first_row = math.floor((min(ys) - parameters.margin) / spacing)
    last_row = math.ceil((max(ys) + parameters.margin) / spacing)
    columns = last_column - first_column + 1
    rows = last_row - first_row + 1
    if columns * rows > MAX_LATTICE_WAYPOINTS:
        west = placed[xs.index(min(xs))][0].id_source()
        east = placed[xs.index(max(xs))][0].id_source()
        south = placed[ys.index(min(ys))][0].id_source()
        north = placed[ys.index(max(ys))][0].id_source()
        raise MapBuildError(
            f"lattice: the landmarks span {max(xs) - min(xs):.0f} m east-west ('{west}' to "
            f"'{east}') and {max(ys) - min(ys):.0f} m north-south ('{south}' to '{north}'); "
            f"a {spacing:g} m lattice would need {columns * rows} waypoints (at most "
            f"{MAX_LATTICE_WAYPOINTS}); check the positions or use a larger spacing")

    def lattice_id(column: int, row: int) -> str:
        return f"g_{column}_{row}"

    # The start first: the south edge's waypoint nearest x = 0 (ties: the western one).
    start_column = min(range(columns),
                       key=lambda column: (abs((first_column + column) * spacing), column))
    order = [(start_column, 0)] + [(column, row) for row in range(rows)
                                   for column in range(columns)
                                   if (column, row) != (start_column, 0)]
    waypoints: dict[str, Waypoint] = {}
    for column, row in order:
        annotations = {"kind": "street"}
        if (column, row) == (start_column, 0):
            annotations["start"] = "yes"
        waypoint_id = lattice_id(column, row)
        waypoints[waypoint_id] = Waypoint(
            waypoint_id, round((first_column + column) * spacing, 3),
            round((first_row + row) * spacing, 3), 0.0, annotations)
    edges: list[Edge] = []
    diagonal = round(spacing * math.sqrt(2.0), 3)
    for row in range(rows):
        for column in range(columns):
            here = lattice_id(column, row)
            for d_column, d_row in ((1, 0), (0, 1), (1, 1), (-1, 1)):
                other_column, other_row = column + d_column, row + d_row
                if 0 <= other_column < columns and other_row < rows:
                    length = diagonal if d_column and d_row else round(spacing, 3)
                    edges.append(Edge(here, lattice_id(other_column, other_row), length))
    landmarks: dict[str, Landmark] = {}
    for (spec, x, y, extra), landmark_id in zip(placed, ids, strict=True):
        x, y = round(x, 3), round(y, 3)
        # The nearest lattice point (axis by axis); a tie rounds up (east, north).
        column = min(max(_round_half_up(x / spacing) - first_column, 0), columns - 1)
        row = min(max(_round_half_up(y / spacing) - first_row, 0), rows - 1)
        anchor = waypoints[lattice_id(column, row)]
        spur_id = f"wp_{landmark_id}"
        if spur_id in waypoints:
            raise MapBuildError(f"lattice: two landmarks would share the waypoint '{spur_id}'")
        annotations = {"kind": "landmark", "landmark": landmark_id, **extra}
        yaw = round(math.atan2(y - anchor.y, x - anchor.x), 6) if (x, y) != (anchor.x,
                                                                             anchor.y) else 0.0
        waypoints[spur_id] = Waypoint(spur_id, x, y, yaw, annotations)
        edges.append(Edge(anchor.id, spur_id, round(math.hypot(x - anchor.x, y - anchor.y), 3)))
        landmarks[landmark_id] = Landmark(landmark_id, spec.name, dict(spec.tags), x, y, spur_id,
                                          spec.images, spec.captions)
    return SemanticMap(name=name, waypoints=waypoints, edges=edges, landmarks=landmarks,
                       frame_id=frame_id)


def _round_half_up(value: float) -> int:
    return int(math.floor(value + 0.5))


def _place(landmark_file: RealLandmarkFile, objects: Sequence[PlacedObject]
           ) -> tuple[list[_Placed], tuple[float, float]]:
    """Return the landmarks (file order) then the objects with their map positions."""
    lat0, lon0 = _origin(landmark_file.landmarks)
    project = _projector(lat0, lon0)
    placed: list[_Placed] = []
    by_name: dict[str, tuple[float, float]] = {}
    for landmark in landmark_file.landmarks:
        x, y = project(landmark.lat, landmark.long)
        by_name[landmark.name] = (x, y)
        placed.append(_Placed(LandmarkSpec(name=landmark.name, tags=dict(landmark.tags)), x, y,
                              {"lat": repr(landmark.lat), "long": repr(landmark.long)}))
    for item in objects:
        if item.kind not in OBJECT_KINDS:
            raise MapBuildError(f"object kind '{item.kind}' is not one the renderer draws; "
                                f"known: {', '.join(OBJECT_KINDS)}")
        if item.anchor not in by_name:
            raise MapBuildError(f"{landmark_file.path}: object '{item.colour} {item.kind}' is "
                                f"placed from landmark '{item.anchor}', which the file does not "
                                "place")
        ax, ay = by_name[item.anchor]
        # No name, no tags: what the object is and its colour are only in its image.
        spec = LandmarkSpec(name="", tags={},
                            id_name=f"{item.colour} {OBJECT_KINDS[item.kind]}")
        placed.append(_Placed(spec, ax + item.east, ay + item.north,
                              {"placed": f"{item.east:g} m east, {item.north:g} m north of "
                                         f"'{item.anchor}'"}))
    return placed, (lat0, lon0)


def map_from_real_json(path: str | os.PathLike[str], name: str | None = None,
                       parameters: LatticeParameters = LatticeParameters(),
                       logger: logging.Logger | None = None
                       ) -> tuple[SemanticMap, BuildReport]:
    """Build a map (no images, no objects) from one real-coordinate landmark file.

    The map is named after the file by default. Returns the map and the build report.
    """
    landmark_file = read_real_landmarks(path, logger)
    placed, _ = _place(landmark_file, ())
    ids = assign_landmark_ids(item.spec.id_source() for item in placed)
    semantic_map = lattice_map(name or Path(path).stem,
                               [(item.spec, item.x, item.y, item.annotations) for item in placed],
                               ids, parameters)
    report = BuildReport(landmark_file.path.name,
                         len(landmark_file.landmarks) + len(landmark_file.skipped),
                         len(landmark_file.landmarks), landmark_file.skipped)
    return semantic_map, report




@dataclass(frozen=True)
class _RealCityPlan:
    """A real city before rendering: the file read, what is placed where, ids, what is drawn."""

    spec: RealCitySpec
    landmark_file: RealLandmarkFile
    placed: list[_Placed]
    ids: list[str]
    origin: tuple[float, float]
    #: Per landmark id, what its image shows (landmarks without an image are absent).
    facts: dict[str, DrawnFacts]


def _plan(name: str, data_folder: str | Path | None,
          logger: logging.Logger | None = None) -> _RealCityPlan:
    """Read real city ``name``'s file and decide, without rendering, every landmark's image."""
    if name not in REAL_CITIES:
        raise MapBuildError(f"unknown real city '{name}'; known: {', '.join(REAL_CITIES)}")
    city = REAL_CITIES[name]
    data = Path(data_folder) if data_folder is not None else osm_real_data_folder()
    landmark_file = read_real_landmarks(data / city.source, logger)
    placed, origin = _place(landmark_file, city.objects)
    ids = assign_landmark_ids(item.spec.id_source() for item in placed)
    facts: dict[str, DrawnFacts] = {}
    storefront_count = 0
    file_landmarks = len(landmark_file.landmarks)
    for index, (item, landmark_id) in enumerate(zip(placed, ids, strict=True)):
        if index >= file_landmarks:  # _place puts the objects after the file's landmarks
            drawn = city.objects[index - file_landmarks]
            facts[landmark_id] = DrawnFacts("object", drawn.colour, object_kind=drawn.kind)
        elif city.storefront_images and has_storefront(item.spec):
            storefront_count += 1
            if storefront_count % 2 == 1:
                facts[landmark_id] = DrawnFacts("storefront", facade_colour_for(item.spec.name),
                                                sign_text=item.spec.name)
    return _RealCityPlan(city, landmark_file, placed, ids, origin, facts)


def real_drawn_facts(name: str, data_folder: str | Path | None = None
                     ) -> dict[str, DrawnFacts]:
    """Return, per landmark id of real city ``name``, what the builder drew in its image.

    The builder's own record (the same plan :func:`build_real_city` renders), computed without
    rendering: the evaluation's truth for references by what an image shows. Landmarks without
    an image are absent. Raises MapBuildError for a city not in ``REAL_CITIES`` or a bad file.
    """
    return _plan(name, data_folder, _RECORD_LOGGER).facts


def build_real_city(name: str, folder: str | os.PathLike[str],
                    data_folder: str | Path | None = None,
                    progress: Callable[[int, int], None] | None = None,
                    logger: logging.Logger | None = None) -> RealCityBuild:
    """Build real city ``name`` (``REAL_CITIES``) into ``folder`` (map.json, images/, attribution).

    ``data_folder`` holds the city's source file (default: the repository's data/osm_real);
    ``progress(done, total)`` is called as images are rendered. An existing images/ folder in
    ``folder`` is replaced. The images carry no captions (module docstring). Returns the saved
    map and the build report.
    """
    plan = _plan(name, data_folder, logger)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    shutil.rmtree(folder / "images", ignore_errors=True)
    rendered: list[tuple[LandmarkSpec, float, float, dict[str, str]]] = []
    for index, (item, landmark_id) in enumerate(zip(plan.placed, plan.ids, strict=True)):
        spec = item.spec
        drawn = plan.facts.get(landmark_id)
        if drawn is not None:
            spec = replace(spec, images=(save_drawn_image(folder, landmark_id, drawn),))
        rendered.append((spec, item.x, item.y, item.annotations))
        if progress is not None:
            progress(index + 1, len(plan.placed))
    semantic_map = lattice_map(name, rendered, plan.ids)
    save_map(semantic_map, folder)
    city, landmark_file = plan.spec, plan.landmark_file
    objects = ", image-only objects and their positions" if city.objects else ""
    lat0, lon0 = plan.origin
    (folder / ATTRIBUTION_FILE).write_text(
        REAL_ATTRIBUTION.format(source=city.source, lat0=lat0, lon0=lon0, objects=objects),
        encoding="utf-8")
    report = BuildReport(city.source, len(landmark_file.landmarks) + len(landmark_file.skipped),
                         len(landmark_file.landmarks), landmark_file.skipped, len(city.objects))
    return RealCityBuild(semantic_map, report)
