"""The paper's cities at true positions (auckland, blackstone): placement, graph, determinism.

Also, for every city (city1-4 and these two): what an image shows stays in its pixels.
"""

from __future__ import annotations

import filecmp
import json
import logging
import math
from pathlib import Path

import pytest
from semantic_map.cli import main
from semantic_map.core.captioning import ColourCaptioner, ShapeCaptioner, caption_semantic_map
from semantic_map.core.cities import BENCHMARK_CITIES, build_city, drawn_facts
from semantic_map.core.errors import MapBuildError
from semantic_map.core.graph import connected_components, is_connected
from semantic_map.core.ids import landmark_id
from semantic_map.core.model import SemanticMap
from semantic_map.core.paths import osm_real_data_folder
from semantic_map.core.real_positions import (
    BLACKSTONE_OBJECTS,
    REAL_CITIES,
    build_real_city,
    map_from_real_json,
    read_real_landmarks,
    real_drawn_facts,
)
from semantic_map.core.storage import load_map

EARTH_RADIUS = 6_371_008.8
#: Caption sources that read the pixels: OCR, OpenCV cues, a remote vision model.
PIXEL_SOURCES = ("ocr:", "opencv:", "remote:")


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("real")
    folders = {}
    for city in ("auckland", "blackstone"):
        folders[city] = root / city
        assert main(["map", "build", "--city", city, "-o", str(folders[city])]) == 0
    return folders


def _source(city: str) -> dict[str, dict[str, object]]:
    return json.loads((osm_real_data_folder() / f"{city}.json").read_text(encoding="utf-8"))


def _expected_positions(city: str) -> dict[str, tuple[float, float]]:
    """Convert the file's lat/long to local metres here, independently of the builder."""
    positioned = {name: (float(entry["lat"]), float(entry["long"]))  # type: ignore[arg-type]
                  for name, entry in _source(city).items() if "lat" in entry}
    lat0 = sum(lat for lat, _ in positioned.values()) / len(positioned)
    lon0 = sum(lon for _, lon in positioned.values()) / len(positioned)
    metres_per_degree = math.pi / 180.0 * EARTH_RADIUS
    return {name: ((lon - lon0) * metres_per_degree * math.cos(math.radians(lat0)),
                   (lat - lat0) * metres_per_degree)
            for name, (lat, lon) in positioned.items()}


def _haversine(a: tuple[float, float], b: tuple[float, float]) -> float:
    lat1, lon1, lat2, lon2 = map(math.radians, (*a, *b))
    h = (math.sin((lat2 - lat1) / 2) ** 2
         + math.cos(lat1) * math.cos(lat2) * math.sin((lon2 - lon1) / 2) ** 2)
    return 2 * EARTH_RADIUS * math.asin(math.sqrt(h))


def test_data_folder_is_in_the_repository() -> None:
    folder = Path(__file__).resolve().parents[4] / "data" / "osm_real"
    assert {"auckland.json", "blackstone.json", "README.md"} <= {p.name for p in folder.iterdir()}
    assert "OpenStreetMap contributors" in (folder / "README.md").read_text(encoding="utf-8")
    found = osm_real_data_folder()
    assert (found / "auckland.json").read_bytes() == (folder / "auckland.json").read_bytes()


@pytest.mark.parametrize("city", ["auckland", "blackstone"])
def test_map_validates_and_loads(city: str, built: dict[str, Path],
                                 capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "validate", str(built[city])]) == 0
    capsys.readouterr()
    assert main(["map", "info", str(built[city]), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["connected"] is True and summary["frame_id"] == "map"
    attribution = (built[city] / "ATTRIBUTION.md").read_text(encoding="utf-8")
    assert "OpenStreetMap contributors" in attribution and "ODbL" in attribution


def test_auckland_counts_and_skipped_landmark(tmp_path: Path,
                                              caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.WARNING):
        build = build_real_city("auckland", tmp_path / "auckland")
    assert len(build.semantic_map.landmarks) == 32
    assert build.report.landmarks_in_file == 33 and build.report.placed == 32
    assert build.report.skipped == ("Ellen Melville Centre",)
    assert "Ellen Melville Centre" in build.report.summary()
    assert any("Ellen Melville Centre" in record.getMessage() for record in caplog.records)
    assert "ellen_melville_centre" not in build.semantic_map.landmarks
    landmarks = list(build.semantic_map.landmarks.values())
    with_image = [lm for lm in landmarks if lm.images]
    assert with_image and len(with_image) < len(landmarks)
    facts = real_drawn_facts("auckland")
    assert set(facts) == {lm.id for lm in with_image}
    for landmark in with_image:
        assert landmark.images[0].kind == "storefront"
        assert landmark.captions == ()  # the builder writes none: they come from the pixels
        assert facts[landmark.id].image_kind == "storefront"
        assert facts[landmark.id].sign_text == landmark.name
    assert all(lm.name for lm in landmarks)
    assert build.semantic_map.landmarks["emporio_u"].tags["level"] == "-1"
    assert all("lat" not in lm.tags and "long" not in lm.tags for lm in landmarks)


def test_blackstone_counts_and_objects(built: dict[str, Path]) -> None:
    semantic_map = load_map(built["blackstone"])
    named = [lm for lm in semantic_map.landmarks.values() if lm.name]
    objects = [lm for lm in semantic_map.landmarks.values() if not lm.name]
    assert len(named) == 6 and len(objects) == len(BLACKSTONE_OBJECTS) == 8
    assert all(not lm.images for lm in named)
    facts = drawn_facts("blackstone")
    assert set(facts) == {lm.id for lm in objects}
    assert {f.object_kind for f in facts.values()} == {"chair", "car", "bicycle_rack"}
    for landmark in objects:
        assert landmark.tags == {}
        assert landmark.images[0].kind == "object"
        assert (built["blackstone"] / landmark.images[0].path).is_file()
        # map build captioned it from the pixels: the colour the builder drew is read back.
        sources = {caption.source for caption in landmark.captions}
        assert {"opencv:colour", "opencv:shape"} <= sources
        colour_caption = next(c.text for c in landmark.captions if c.source == "opencv:colour")
        assert facts[landmark.id].colour in colour_caption
    assert {"red_chair", "blue_car", "grey_bicycle_rack"} <= set(semantic_map.landmarks)
    # Placed at their documented offsets from named landmarks.
    positions = {lm.name: (lm.x, lm.y) for lm in named}
    for item in BLACKSTONE_OBJECTS:
        landmark = semantic_map.landmarks[landmark_id(f"{item.colour} {item.kind}")]
        assert (facts[landmark.id].object_kind, facts[landmark.id].colour) == (item.kind,
                                                                              item.colour)
        ax, ay = positions[item.anchor]
        assert math.isclose(landmark.x, ax + item.east, abs_tol=2e-3)
        assert math.isclose(landmark.y, ay + item.north, abs_tol=2e-3)


@pytest.mark.parametrize("city", ["auckland", "blackstone"])
def test_positions_are_true(city: str, built: dict[str, Path]) -> None:
    semantic_map = load_map(built[city])
    expected = _expected_positions(city)
    by_name = {lm.name: lm for lm in semantic_map.landmarks.values() if lm.name}
    assert set(by_name) == set(expected)
    for name, (x, y) in expected.items():
        landmark = by_name[name]
        assert math.hypot(landmark.x - x, landmark.y - y) < 0.5, name
        waypoint = semantic_map.waypoints[landmark.waypoint_id]
        assert (waypoint.x, waypoint.y) == (landmark.x, landmark.y)


@pytest.mark.parametrize(("city", "first", "second"), [
    ("auckland", "The Shelf", "Cahn's wine and spirits"),   # the two ends, about 170 m
    ("auckland", "Sophia", "Jason Books"),
    ("blackstone", "Marigold Dental Studio", "Wildflour"),
])
def test_distances_match_haversine(city: str, first: str, second: str,
                                   built: dict[str, Path]) -> None:
    source = _source(city)
    semantic_map = load_map(built[city])
    a = semantic_map.landmarks[landmark_id(first)]
    b = semantic_map.landmarks[landmark_id(second)]
    true = _haversine((source[first]["lat"], source[first]["long"]),  # type: ignore[arg-type]
                      (source[second]["lat"], source[second]["long"]))  # type: ignore[arg-type]
    assert true > 5.0
    assert math.isclose(math.hypot(a.x - b.x, a.y - b.y), true, rel_tol=0.01)


def _reachable(semantic_map: SemanticMap, start: str, removed: str | None = None) -> set[str]:
    components = connected_components(semantic_map, removed=[removed] if removed else [])
    return next(component for component in components if start in component)


@pytest.mark.parametrize("city", ["auckland", "blackstone"])
def test_graph_reachable_and_robust(city: str, built: dict[str, Path]) -> None:
    semantic_map = load_map(built[city])
    start = next(iter(semantic_map.waypoints))
    assert semantic_map.waypoints[start].annotations["kind"] == "street"
    assert is_connected(semantic_map)
    landmark_waypoints = {lm.waypoint_id for lm in semantic_map.landmarks.values()}
    assert len(landmark_waypoints) == len(semantic_map.landmarks)
    labels = semantic_map.labels()
    for landmark in semantic_map.landmarks.values():
        assert labels[landmark.waypoint_id] == {landmark.id}
        spurs = [e for e in semantic_map.edges if landmark.waypoint_id in (e.a, e.b)]
        assert len(spurs) == 1 and spurs[0].length <= 5.0 / math.sqrt(2) + 1e-3
        other = spurs[0].a if spurs[0].b == landmark.waypoint_id else spurs[0].b
        assert semantic_map.waypoints[other].annotations["kind"] == "street"
    for removed in sorted(landmark_waypoints):
        reachable = _reachable(semantic_map, start, removed)
        assert reachable == set(semantic_map.waypoints) - {removed}, removed
    for edge in semantic_map.edges:
        assert math.isclose(edge.length, semantic_map.distance(edge.a, edge.b), abs_tol=2e-3)


@pytest.mark.parametrize("city", ["auckland", "blackstone"])
def test_build_is_byte_deterministic(city: str, tmp_path: Path) -> None:
    build_city(city, tmp_path / "one")
    build_city(city, tmp_path / "two")
    comparison = filecmp.dircmp(tmp_path / "one", tmp_path / "two")
    assert not comparison.diff_files and not comparison.left_only
    assert filecmp.cmp(tmp_path / "one" / "map.json", tmp_path / "two" / "map.json",
                       shallow=False)
    images = sorted((tmp_path / "one" / "images").iterdir())
    assert images
    assert all(filecmp.cmp(image, tmp_path / "two" / "images" / image.name, shallow=False)
               for image in images)


def test_render(built: dict[str, Path], tmp_path: Path) -> None:
    for city, folder in built.items():
        output = tmp_path / f"{city}.png"
        assert main(["map", "render", str(folder), "-o", str(output)]) == 0
        assert output.read_bytes()[:4] == b"\x89PNG"


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.json"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(("document", "words"), [
    ({"Cafe A": {"lat": 1.0, "long": 2.0}, "Cafe B": {"long": 2.0, "amenity": "cafe"}},
     ["Cafe B", "no 'lat'"]),
    ({"Cafe A": {"lat": "north", "long": 2.0}}, ["Cafe A", "'lat' must be a number"]),
    ({"Cafe A": {"lat": 1.0, "long": None}}, ["Cafe A", "'long' must be a number"]),
    ({"Cafe A": {"lat": 91.0, "long": 2.0}}, ["Cafe A", "outside"]),
    ({"Cafe A": {"lat": True, "long": 2.0}}, ["Cafe A", "'lat' must be a number"]),
    ({"Cafe A": ["not", "tags"]}, ["Cafe A", "expected an object"]),
    ({"Cafe A": {"amenity": "cafe"}}, ["no landmark has a position", "Cafe A"]),
    ({}, ["non-empty"]),
])
def test_bad_input_names_file_and_landmark(document: object, words: list[str],
                                           tmp_path: Path) -> None:
    path = _write(tmp_path, json.dumps(document))
    with pytest.raises(MapBuildError) as error:
        read_real_landmarks(path)
    message = str(error.value)
    assert str(path) in message
    for word in words:
        assert word in message


@pytest.mark.parametrize("text", ["", "  \n", "{not json"])
def test_empty_or_broken_file(text: str, tmp_path: Path) -> None:
    path = _write(tmp_path, text)
    with pytest.raises(MapBuildError, match="bad.json"):
        map_from_real_json(path)


def test_bad_file_through_the_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = tmp_path / "data"
    data.mkdir()
    (data / "blackstone.json").write_text('{"Rasoi": {"lat": "x", "long": -71.39}}')
    assert main(["map", "build", "--city", "blackstone", "--data", str(data), "-o",
                 str(tmp_path / "out")]) == 1
    error = capsys.readouterr().err
    assert "blackstone.json" in error and "Rasoi" in error


def test_far_apart_landmarks_refused(tmp_path: Path) -> None:
    path = _write(tmp_path, json.dumps({"Here": {"lat": 0.0, "long": 0.0},
                                        "Far Away": {"lat": 1.0, "long": 1.0}}))
    with pytest.raises(MapBuildError, match="Far Away"):
        map_from_real_json(path)


def test_map_from_real_json_without_images() -> None:
    semantic_map, report = map_from_real_json(osm_real_data_folder() / "blackstone.json")
    assert semantic_map.name == "blackstone" and report.placed == 6 and not report.skipped
    assert not any(lm.images for lm in semantic_map.landmarks.values())


@pytest.mark.parametrize("city", [*BENCHMARK_CITIES, *REAL_CITIES])
def test_image_only_landmarks_keep_their_facts_in_the_pixels(city: str, tmp_path: Path) -> None:
    """No builder text about an image: no object/colour tags, no caption but pixel readers'."""
    semantic_map = build_city(city, tmp_path / city)
    facts = drawn_facts(city)
    image_only = {lm.id for lm in semantic_map.landmarks.values() if not lm.name}
    assert image_only == {i for i, f in facts.items() if f.image_kind == "object"}
    assert image_only or city == "auckland"
    assert {lm.id for lm in semantic_map.landmarks.values() if lm.images} == set(facts)
    for landmark in semantic_map.landmarks.values():
        assert landmark.captions == (), landmark.id  # the builder writes no caption at all
        if landmark.id in image_only:
            assert landmark.tags == {} and landmark.images, landmark.id
    document = (tmp_path / city / "map.json").read_text(encoding="utf-8")
    assert '"object":' not in document and '"colour":' not in document
    captioned, _ = caption_semantic_map(semantic_map, tmp_path / city,
                                        [ColourCaptioner(), ShapeCaptioner()])
    for landmark in captioned.landmarks.values():
        assert landmark.images or landmark.captions == ()
        for caption in landmark.captions:
            assert caption.source.startswith(PIXEL_SOURCES), (landmark.id, caption.source)
    assert all(captioned.landmarks[i].captions for i in facts)  # every image is read


def test_built_real_maps_have_only_pixel_captions(built: dict[str, Path]) -> None:
    """What map build writes (OCR, colour, shape on the builder's images) and nothing else."""
    for city, folder in built.items():
        semantic_map = load_map(folder)
        captioned = [lm for lm in semantic_map.landmarks.values() if lm.captions]
        assert {lm.id for lm in captioned} == set(drawn_facts(city)), city
        assert all(c.source.startswith(PIXEL_SOURCES)
                   for lm in captioned for c in lm.captions), city
    store = load_map(built["auckland"]).landmarks["jason_books"]
    assert ("a sign reading 'Jason Books'", "ocr:rapidocr") in {
        (c.text, c.source) for c in store.captions}


def test_real_drawn_facts_refuses_an_unknown_city() -> None:
    with pytest.raises(MapBuildError, match="unknown real city 'atlantis'"):
        real_drawn_facts("atlantis")
    with pytest.raises(MapBuildError, match="unknown city 'atlantis'"):
        drawn_facts("atlantis")
