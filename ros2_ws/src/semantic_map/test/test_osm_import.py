"""OpenStreetMap import: a tiny hand-written .osm file, and the real Helsinki extract."""

from __future__ import annotations

import math
import time
from pathlib import Path

import pytest
from semantic_map.core.errors import MapBuildError
from semantic_map.core.graph import is_connected
from semantic_map.core.osm_import import (
    BoundingBox,
    bundled_helsinki_extract,
    map_from_osm,
    parse_bbox,
)
from semantic_map.core.storage import load_map, save_map

TINY_OSM = """<?xml version="1.0" encoding="UTF-8"?>
<osm version="0.6" generator="test">
  <bounds minlat="60.0000" minlon="25.0000" maxlat="60.0020" maxlon="25.0040"/>
  <node id="1" lat="60.0010" lon="25.0000" version="1"/>
  <node id="2" lat="60.0010" lon="25.0010" version="1"/>
  <node id="3" lat="60.0010" lon="25.0020" version="1"/>
  <node id="4" lat="60.0010" lon="25.0030" version="1"/>
  <node id="5" lat="60.0000" lon="25.0020" version="1"/>
  <node id="6" lat="60.0020" lon="25.0020" version="1"/>
  <node id="7" lat="60.0015" lon="25.0035" version="1"/>
  <node id="8" lat="60.0015" lon="25.0038" version="1"/>
  <node id="20" lat="60.0012" lon="25.0012" version="1">
    <tag k="name" v="Kahvila Pääposti"/><tag k="amenity" v="cafe"/>
  </node>
  <node id="21" lat="60.0008" lon="25.0025" version="1">
    <tag k="name" v="Kahvila Paaposti"/><tag k="amenity" v="cafe"/>
  </node>
  <node id="22" lat="60.0030" lon="25.0025" version="1">
    <tag k="name" v="Outside"/><tag k="shop" v="books"/>
  </node>
  <node id="23" lat="60.0011" lon="25.0001" version="1"><tag k="name" v="Just a name"/></node>
  <way id="100" version="1">
    <nd ref="1"/><nd ref="2"/><nd ref="3"/><nd ref="4"/>
    <tag k="highway" v="residential"/><tag k="name" v="Testikatu"/>
  </way>
  <way id="101" version="1">
    <nd ref="5"/><nd ref="3"/><nd ref="6"/><tag k="highway" v="footway"/>
  </way>
  <way id="102" version="1">
    <nd ref="7"/><nd ref="8"/><tag k="highway" v="service"/>
  </way>
</osm>
"""


@pytest.fixture()
def tiny_osm(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.osm"
    path.write_text(TINY_OSM, encoding="utf-8")
    return path


def test_tiny_file(tiny_osm: Path, tmp_path: Path) -> None:
    semantic_map = map_from_osm(tiny_osm, parse_bbox("60.0,25.0,60.002,25.004"), name="tiny")
    # Clash numbered in OSM id order; the tag-less named node and the outside shop are left out.
    assert sorted(semantic_map.landmarks) == ["kahvila_paaposti", "kahvila_paaposti_2"]
    first = semantic_map.landmarks["kahvila_paaposti"]
    assert first.name == "Kahvila Pääposti" and first.tags["amenity"] == "cafe"
    # Equirectangular metres around the box centre (60.001, 25.002).
    scale_x = math.radians(1) * 6_371_008.8 * math.cos(math.radians(60.001))
    assert first.x == pytest.approx((25.0012 - 25.002) * scale_x, abs=0.01)
    assert first.y == pytest.approx((60.0012 - 60.001) * math.radians(1) * 6_371_008.8,
                                    abs=0.01)
    # The isolated service road (nodes 7, 8) is not in the largest component.
    assert "n7" not in semantic_map.waypoints and "n8" not in semantic_map.waypoints
    assert {"n1", "n3", "n4", "n5", "n6"} <= set(semantic_map.waypoints)
    assert is_connected(semantic_map)
    for landmark in semantic_map.landmarks.values():
        assert is_connected(semantic_map, removed=[landmark.waypoint_id])
    # Street edges follow the way: 1-3 is two segments of 0.001 degrees of longitude.
    lengths = {frozenset((e.a, e.b)): e.length for e in semantic_map.edges}
    assert lengths[frozenset(("n1", "n2"))] == pytest.approx(0.001 * scale_x, rel=1e-3)
    assert lengths[frozenset(("n3", "n4"))] == pytest.approx(0.001 * scale_x, rel=1e-3)
    spur = lengths[frozenset(("n2", "wp_kahvila_paaposti"))]
    assert spur == pytest.approx(math.hypot(0.0002 * scale_x, 0.0002 * 111_195.08), rel=1e-3)
    save_map(semantic_map, tmp_path / "tiny_map")
    assert load_map(tmp_path / "tiny_map") == semantic_map


@pytest.mark.parametrize("text", ["1,2,3", "a,b,c,d", "60.2,24,60.1,25", "0,10,1,5"])
def test_bad_bbox(text: str) -> None:
    with pytest.raises(MapBuildError, match="bbox"):
        parse_bbox(text)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(MapBuildError, match="no such OSM file"):
        map_from_osm(tmp_path / "nope.osm.pbf")


def test_empty_box(tiny_osm: Path) -> None:
    with pytest.raises(MapBuildError, match="no walkable street"):
        map_from_osm(tiny_osm, BoundingBox(10.0, 10.0, 10.1, 10.1))


def test_helsinki_extract() -> None:
    start = time.perf_counter()
    semantic_map = map_from_osm(bundled_helsinki_extract(), name="helsinki")
    elapsed = time.perf_counter() - start
    assert elapsed < 60.0
    named = [lm for lm in semantic_map.landmarks.values() if lm.name]
    assert len(named) >= 1000
    assert is_connected(semantic_map)
    assert "paaposti" in semantic_map.landmarks
    # The extract spans about 1 km east-west and 1.7 km north-south.
    xs = [lm.x for lm in named]
    ys = [lm.y for lm in named]
    assert 500 < max(xs) - min(xs) < 1500 and 1000 < max(ys) - min(ys) < 2000
