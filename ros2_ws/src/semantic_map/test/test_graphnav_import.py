"""GraphNav import on a small map export written here with the bosdyn-api protobufs."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest

pytest.importorskip("bosdyn.api")

from bosdyn.api import image_pb2  # noqa: E402
from bosdyn.api.graph_nav import map_pb2  # noqa: E402
from semantic_map.core.errors import MapBuildError  # noqa: E402
from semantic_map.core.graph import is_connected  # noqa: E402
from semantic_map.core.graphnav_import import map_from_graphnav  # noqa: E402
from semantic_map.core.storage import load_map, save_map  # noqa: E402


def _edge(graph: map_pb2.Graph, a: str, b: str, x: float, y: float, yaw: float) -> None:
    edge = graph.edges.add()
    edge.id.from_waypoint, edge.id.to_waypoint = a, b
    edge.from_tform_to.position.x, edge.from_tform_to.position.y = x, y
    edge.from_tform_to.rotation.z = math.sin(yaw / 2)
    edge.from_tform_to.rotation.w = math.cos(yaw / 2)


def _export(folder: Path, anchored: bool = False) -> Path:
    graph = map_pb2.Graph()
    names = {"hollow-gecko-1": "waypoint_0", "hollow-gecko-2": "Kitchen door",
             "hollow-gecko-3": "waypoint_2", "hollow-gecko-4": "Red chair"}
    for waypoint_id, name in names.items():
        waypoint = graph.waypoints.add()
        waypoint.id = waypoint_id
        waypoint.snapshot_id = f"snapshot_{waypoint_id}"
        waypoint.annotations.name = name
    # 1 -> 2: 2 m ahead, then turn left 90 degrees; 2 -> 3: 3 m ahead (so north); 4 -> 2 back.
    _edge(graph, "hollow-gecko-1", "hollow-gecko-2", 2.0, 0.0, math.pi / 2)
    _edge(graph, "hollow-gecko-2", "hollow-gecko-3", 3.0, 0.0, 0.0)
    _edge(graph, "hollow-gecko-4", "hollow-gecko-2", 0.0, 1.5, 0.0)
    if anchored:
        for index, waypoint_id in enumerate(names):
            anchor = graph.anchoring.anchors.add()
            anchor.id = waypoint_id
            anchor.seed_tform_waypoint.position.x = 10.0 * index
            anchor.seed_tform_waypoint.rotation.w = 1.0
    folder.mkdir(parents=True)
    (folder / "graph").write_bytes(graph.SerializeToString())
    snapshots = folder / "waypoint_snapshots"
    snapshots.mkdir()
    picture = np.zeros((24, 32, 3), np.uint8)
    picture[:, :, 2] = 200  # red in BGR
    snapshot = map_pb2.WaypointSnapshot(id="snapshot_hollow-gecko-4")
    jpeg = snapshot.images.add()
    jpeg.source.name = "frontleft_fisheye_image"
    jpeg.shot.image.format = image_pb2.Image.FORMAT_JPEG
    jpeg.shot.image.rows, jpeg.shot.image.cols = 24, 32
    jpeg.shot.image.data = cv2.imencode(".jpg", picture)[1].tobytes()
    raw = snapshot.images.add()
    raw.source.name = "hand_color_image"
    raw.shot.image.format = image_pb2.Image.FORMAT_RAW
    raw.shot.image.pixel_format = image_pb2.Image.PIXEL_FORMAT_RGB_U8
    raw.shot.image.rows, raw.shot.image.cols = 24, 32
    raw.shot.image.data = cv2.cvtColor(picture, cv2.COLOR_BGR2RGB).tobytes()
    depth = snapshot.images.add()
    depth.shot.image.format = image_pb2.Image.FORMAT_RAW
    depth.shot.image.pixel_format = image_pb2.Image.PIXEL_FORMAT_DEPTH_U16
    (snapshots / "snapshot_hollow-gecko-4").write_bytes(snapshot.SerializeToString())
    return folder


def test_import_chains_edge_transforms(tmp_path: Path) -> None:
    export = _export(tmp_path / "export")
    semantic_map = map_from_graphnav(export, tmp_path / "map", name="lab")
    positions = {w.id: (w.x, w.y) for w in semantic_map.waypoints.values()}
    assert positions["hollow-gecko-1"] == pytest.approx((0.0, 0.0))
    assert positions["hollow-gecko-2"] == pytest.approx((2.0, 0.0))
    assert positions["hollow-gecko-3"] == pytest.approx((2.0, 3.0), abs=1e-6)
    # 4 -> 2 is 1.5 m to 4's left; 2 faces north, so 4 is 1.5 m east of 2 facing north.
    assert positions["hollow-gecko-4"] == pytest.approx((3.5, 0.0), abs=1e-6)
    assert semantic_map.waypoints["hollow-gecko-3"].yaw == pytest.approx(math.pi / 2, abs=1e-6)
    assert sorted(e.length for e in semantic_map.edges) == pytest.approx([1.5, 2.0, 3.0])
    assert is_connected(semantic_map)
    assert sorted(semantic_map.landmarks) == ["kitchen_door", "red_chair"]
    chair = semantic_map.landmarks["red_chair"]
    assert chair.waypoint_id == "hollow-gecko-4" and len(chair.images) == 2
    assert {Path(i.path).suffix for i in chair.images} == {".jpg", ".png"}
    png = cv2.imread(str(tmp_path / "map" / next(i.path for i in chair.images
                                                  if i.path.endswith(".png"))))
    assert png.shape == (24, 32, 3) and png[0, 0].tolist() == [0, 0, 200]
    save_map(semantic_map, tmp_path / "map")
    assert load_map(tmp_path / "map") == semantic_map


def test_import_uses_anchoring(tmp_path: Path) -> None:
    semantic_map = map_from_graphnav(_export(tmp_path / "export", anchored=True))
    assert semantic_map.waypoints["hollow-gecko-3"].x == pytest.approx(20.0)
    assert all(not w.images for w in semantic_map.waypoints.values())


def test_cli_build_graphnav(tmp_path: Path) -> None:
    from semantic_map.cli import main

    export = _export(tmp_path / "export")
    assert main(["map", "build", "--graphnav", str(export), "-o", str(tmp_path / "lab")]) == 0
    assert main(["map", "validate", str(tmp_path / "lab")]) == 0
    assert "red_chair" in load_map(tmp_path / "lab").landmarks


def test_bad_export(tmp_path: Path) -> None:
    with pytest.raises(MapBuildError, match="GraphNav"):
        map_from_graphnav(tmp_path)
    (tmp_path / "graph").write_bytes(b"\xff\xff\xff")
    with pytest.raises(MapBuildError, match="graph"):
        map_from_graphnav(tmp_path)
