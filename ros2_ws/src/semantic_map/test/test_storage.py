"""The map folder format: round trip, and each rejection reason on broken copies."""

from __future__ import annotations

import json
import shutil
import struct
import time
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from semantic_map.core.cities import build_city
from semantic_map.core.errors import MapError
from semantic_map.core.model import Caption, Edge, ImageRef, Landmark, SemanticMap, Waypoint
from semantic_map.core.paths import bundled_map_path
from semantic_map.core.storage import MAP_FILE, MAX_IMAGE_BYTES, load_map, save_map, validate_map


@pytest.fixture(scope="module")
def built_city(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("city") / "city1"
    build_city("city1", folder)
    return folder


@pytest.fixture()
def broken(built_city: Path, tmp_path: Path) -> Path:
    folder = tmp_path / "broken"
    shutil.copytree(built_city, folder)
    return folder


def _edit(folder: Path, change: Callable[[dict[str, Any]], None]) -> None:
    path = folder / MAP_FILE
    document = json.loads(path.read_text())
    change(document)
    path.write_text(json.dumps(document))


def _png(width: int, height: int) -> bytes:
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    chunk = b"IHDR" + header
    return (b"\x89PNG\r\n\x1a\n" + struct.pack(">I", len(header)) + chunk
            + struct.pack(">I", zlib.crc32(chunk)))


def _first_image_landmark(document: dict[str, Any]) -> dict[str, Any]:
    return next(lm for lm in document["landmarks"] if lm["images"])


def test_round_trip(tmp_path: Path) -> None:
    semantic_map = SemanticMap(
        name="tiny", frame_id="odom",
        waypoints={"a": Waypoint("a", 0.0, 0.0), "b": Waypoint("b", 3.5, -1.25, 0.5,
                                                                 {"street": "Main St"})},
        edges=[Edge("a", "b", 3.72)],
        landmarks={"paaposti": Landmark(
            "paaposti", "Pääposti", {"amenity": "post_office"}, 4.0, -1.0, "b",
            (), (Caption("A yellow building.", "ocr"),))})
    save_map(semantic_map, tmp_path / "tiny")
    assert load_map(tmp_path / "tiny") == semantic_map


def test_built_city_round_trip_and_valid(built_city: Path, tmp_path: Path) -> None:
    semantic_map = load_map(built_city)
    assert validate_map(built_city) == []
    save_map(semantic_map, tmp_path / "copy", image_source=built_city)
    assert load_map(tmp_path / "copy") == semantic_map


def test_bundled_boston_map() -> None:
    folder = bundled_map_path()
    semantic_map = load_map(folder)
    for landmark_id in ("panera_bread", "jiaho_supermarket", "happy_lamb_hot_pot"):
        assert landmark_id in semantic_map.landmarks
    assert any(lm.images for lm in semantic_map.landmarks.values())
    total = sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())
    assert total < 3 * 1024 * 1024


def test_load_175_landmarks_under_two_seconds(tmp_path: Path) -> None:
    build_city("city4", tmp_path / "city4")
    start = time.perf_counter()
    semantic_map = load_map(tmp_path / "city4")
    elapsed = time.perf_counter() - start
    assert len(semantic_map.landmarks) == 175
    assert elapsed < 2.0


def _only(folder: Path, *fragments: str) -> str:
    with pytest.raises(MapError) as raised:
        load_map(folder)
    problems = validate_map(folder)
    assert problems, "validate_map found nothing"
    assert problems == raised.value.problems
    message = str(raised.value)
    assert str(folder / MAP_FILE) in message or str(folder) in message
    for fragment in fragments:
        assert fragment in message, message
    return message


def test_missing_image(broken: Path) -> None:
    document = json.loads((broken / MAP_FILE).read_text())
    landmark = _first_image_landmark(document)
    (broken / landmark["images"][0]["path"]).unlink()
    _only(broken, "missing image", f"({landmark['id']}).images[0].path")


def test_edge_to_unknown_waypoint(broken: Path) -> None:
    _edit(broken, lambda d: d["edges"][2].update(b="nowhere"))
    _only(broken, "edges[2].b", "unknown waypoint 'nowhere'")


def test_duplicate_waypoint_id(broken: Path) -> None:
    _edit(broken, lambda d: d["waypoints"].append(dict(d["waypoints"][0])))
    _only(broken, "duplicate waypoint id", "i_0_0")


def test_duplicate_landmark_id(broken: Path) -> None:
    _edit(broken, lambda d: d["landmarks"].append(dict(d["landmarks"][1])))
    _only(broken, "duplicate landmark id")


@pytest.mark.parametrize("path", ["../outside.png", "/etc/hostname.png", "images/../../x.png"])
def test_image_path_leaving_folder(broken: Path, path: str) -> None:
    _edit(broken, lambda d: _first_image_landmark(d)["images"][0].update(path=path))
    _only(broken, "leaves the map folder", path)


def test_image_symlink_leaving_folder(broken: Path, tmp_path: Path) -> None:
    outside = tmp_path / "outside.png"
    outside.write_bytes(_png(10, 10))
    (broken / "images" / "link.png").symlink_to(outside)
    _edit(broken, lambda d: _first_image_landmark(d)["images"][0].update(
        path="images/link.png"))
    _only(broken, "leaves the map folder")


def test_image_too_many_pixels(broken: Path) -> None:
    document = json.loads((broken / MAP_FILE).read_text())
    (broken / _first_image_landmark(document)["images"][0]["path"]).write_bytes(_png(9000, 20))
    _only(broken, "too large", "9000x20")


def test_image_too_many_bytes(broken: Path) -> None:
    document = json.loads((broken / MAP_FILE).read_text())
    path = broken / _first_image_landmark(document)["images"][0]["path"]
    path.write_bytes(_png(10, 10) + bytes(MAX_IMAGE_BYTES))
    _only(broken, "too large", "bytes")


def test_not_an_image(broken: Path) -> None:
    document = json.loads((broken / MAP_FILE).read_text())
    (broken / _first_image_landmark(document)["images"][0]["path"]).write_text("hello")
    _only(broken, "not a readable PNG or JPEG")


@pytest.mark.parametrize(("field", "value", "fragment"), [
    ("x", "12", "expected a number"),
    ("y", None, "expected a number"),
    ("x", float("nan"), "finite"),
    ("yaw", float("inf"), "finite"),
])
def test_bad_waypoint_numbers(broken: Path, field: str, value: Any, fragment: str) -> None:
    waypoint_id = json.loads((broken / MAP_FILE).read_text())["waypoints"][3]["id"]
    _edit(broken, lambda d: d["waypoints"][3].update({field: value}))
    _only(broken, f"waypoints[3] ({waypoint_id}).{field}", fragment)


def test_negative_edge_length(broken: Path) -> None:
    _edit(broken, lambda d: d["edges"][0].update(length=-1))
    _only(broken, "edges[0].length", "at least 0")


def test_landmark_at_unknown_waypoint(broken: Path) -> None:
    _edit(broken, lambda d: d["landmarks"][0].update(waypoint_id="w404"))
    _only(broken, "landmarks[0]", ".waypoint_id", "unknown waypoint 'w404'")


def test_landmark_id_not_a_proposition(broken: Path) -> None:
    _edit(broken, lambda d: d["landmarks"][0].update(id="Panera Bread"))
    _only(broken, "not a valid proposition")


def test_missing_map_file_and_bad_json(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    _only(tmp_path / "empty", "missing map.json")
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / MAP_FILE).write_text("{\"waypoints\": [")
    _only(tmp_path / "bad", "not valid JSON")
    _only(tmp_path / "absent", "no map folder")


def test_all_problems_listed(broken: Path) -> None:
    def change(document: dict[str, Any]) -> None:
        document["edges"][0]["a"] = "ghost"
        document["landmarks"][0]["x"] = "far"
    _edit(broken, change)
    problems = validate_map(broken)
    assert len(problems) == 2
    assert "ghost" in problems[0] and "far" in problems[1]


def test_save_refuses_a_bad_map(tmp_path: Path) -> None:
    semantic_map = SemanticMap("bad", {"a": Waypoint("a", 0, 0)}, [Edge("a", "b", 1.0)], {})
    with pytest.raises(MapError, match="unknown waypoint 'b'"):
        save_map(semantic_map, tmp_path / "bad")
    assert not (tmp_path / "bad" / MAP_FILE).exists()


def test_image_refs_without_files_fail_to_load(tmp_path: Path) -> None:
    semantic_map = SemanticMap("m", {"a": Waypoint("a", 0, 0, images=(ImageRef("images/a.png"),))},
                               [], {})
    save_map(semantic_map, tmp_path / "m")
    assert "missing image 'images/a.png'" in " ".join(validate_map(tmp_path / "m"))
