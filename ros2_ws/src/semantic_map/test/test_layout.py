"""The Lang2LTL street-grid layout and the benchmark cities: deterministic and connected."""

from __future__ import annotations

import filecmp
import math
from pathlib import Path

import pytest
from semantic_map.core.cities import BENCHMARK_CITIES, CITIES, build_city
from semantic_map.core.graph import connected_components, is_connected
from semantic_map.core.lang2ltl_layout import LandmarkSpec, layout_map, map_from_lang2ltl_json
from semantic_map.core.paths import lang2ltl_data_folder
from semantic_map.core.storage import load_map

BOSTON_JSON = lang2ltl_data_folder() / "osm_landmarks" / "boston.json"


def _street_graph_stays_connected(semantic_map, removed: str) -> bool:
    return is_connected(semantic_map, removed=[removed])


def test_boston_layout_ids_and_positions() -> None:
    semantic_map = map_from_lang2ltl_json(BOSTON_JSON)
    assert len(semantic_map.landmarks) == 39
    for landmark_id in ("panera_bread", "jiaho_supermarket", "happy_lamb_hot_pot",
                        "lm_62_on_the_park"):
        landmark = semantic_map.landmarks[landmark_id]
        assert landmark.waypoint_id == f"wp_{landmark_id}"
    assert semantic_map.landmarks["panera_bread"].tags["amenity"] == "fast_food"


def test_layout_is_deterministic() -> None:
    assert map_from_lang2ltl_json(BOSTON_JSON) == map_from_lang2ltl_json(BOSTON_JSON)


@pytest.mark.parametrize("count", [1, 2, 7, 39, 175])
def test_layout_connected_and_every_landmark_removable(count: int) -> None:
    specs = [LandmarkSpec(name=f"Shop {index}") for index in range(count)]
    semantic_map = layout_map("grid", specs)
    assert len(semantic_map.landmarks) == count
    assert is_connected(semantic_map)
    labels = semantic_map.labels()
    for landmark in semantic_map.landmarks.values():
        assert labels[landmark.waypoint_id] == {landmark.id}
        assert is_connected(semantic_map, removed=[landmark.waypoint_id])
    for edge in semantic_map.edges:
        assert math.isclose(edge.length, semantic_map.distance(edge.a, edge.b), abs_tol=1e-3)


def test_landmark_waypoints_beside_streets() -> None:
    semantic_map = map_from_lang2ltl_json(BOSTON_JSON)
    for landmark in semantic_map.landmarks.values():
        spur = [e for e in semantic_map.edges if landmark.waypoint_id in (e.a, e.b)]
        assert len(spur) == 1
        assert 1.0 <= spur[0].length <= 20.0


@pytest.mark.parametrize("name", BENCHMARK_CITIES)
def test_benchmark_city(name: str, tmp_path: Path) -> None:
    semantic_map = build_city(name, tmp_path / name)
    assert load_map(tmp_path / name) == semantic_map
    assert len(semantic_map.landmarks) == CITIES[name].total
    assert len(connected_components(semantic_map)) == 1
    landmarks = list(semantic_map.landmarks.values())
    text_only = [lm for lm in landmarks if lm.name and not lm.images]
    image_only = [lm for lm in landmarks if not lm.name and lm.images]
    both = [lm for lm in landmarks if lm.name and lm.images]
    assert text_only and image_only and both
    assert sum(lm.tags.get("amenity") == "cafe" for lm in landmarks) >= 2
    assert {"red_bicycle", "yellow_bicycle"} <= set(semantic_map.landmarks)
    for landmark in image_only + both:  # the pixels only: captions come from map caption
        assert landmark.captions == ()
    assert all(landmark.tags == {} for landmark in image_only)


def test_city_build_is_byte_deterministic(tmp_path: Path) -> None:
    build_city("city2", tmp_path / "one")
    build_city("city2", tmp_path / "two")
    comparison = filecmp.dircmp(tmp_path / "one", tmp_path / "two")
    assert not comparison.diff_files and not comparison.left_only
    images = filecmp.dircmp(tmp_path / "one" / "images", tmp_path / "two" / "images")
    assert images.left_list and not images.diff_files
    assert all(filecmp.cmp(tmp_path / "one" / "images" / f, tmp_path / "two" / "images" / f,
                           shallow=False) for f in images.left_list)
