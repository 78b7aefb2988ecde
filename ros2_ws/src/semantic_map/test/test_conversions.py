"""Map <-> message conversions: build -> save -> load -> msg -> back gives the same map."""

from __future__ import annotations

from pathlib import Path

import pytest
from lang2ltl2_msgs.msg import SemanticMap as SemanticMapMsg
from rclpy.serialization import deserialize_message, serialize_message
from semantic_map.conversions import images_from_msg, map_from_msg, map_to_msg
from semantic_map.core.cities import build_city
from semantic_map.core.errors import MapError
from semantic_map.core.storage import load_map, save_map


@pytest.fixture(scope="module")
def city(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("maps") / "city3"
    build_city("city3", folder)
    return folder


def test_round_trip_through_serialized_message(city: Path, tmp_path: Path) -> None:
    semantic_map = load_map(city)
    message = map_to_msg(semantic_map, map_folder=city)
    received = deserialize_message(serialize_message(message), SemanticMapMsg)
    back = map_from_msg(received, image_folder=tmp_path / "received")
    assert back == semantic_map
    save_map(back, tmp_path / "received")
    assert load_map(tmp_path / "received") == semantic_map
    for landmark in semantic_map.landmarks.values():
        for image in landmark.images:
            assert (tmp_path / "received" / image.path).read_bytes() == \
                (city / image.path).read_bytes()


def test_message_contents(city: Path) -> None:
    semantic_map = load_map(city)
    message = map_to_msg(semantic_map, map_folder=city)
    assert message.name == "city3" and message.header.frame_id == "map"
    assert len(message.landmarks) == 44
    with_images = [lm for lm in message.landmarks if lm.images]
    assert with_images
    image = with_images[0].images[0]
    assert image.format == "png" and bytes(image.data[:4]) == b"\x89PNG"
    assert image.header.frame_id.split(":", 1)[1] == semantic_map.landmarks[
        with_images[0].id].images[0].path
    assert len(with_images[0].captions) == len(with_images[0].caption_sources)


def test_without_images_keeps_references(city: Path) -> None:
    semantic_map = load_map(city)
    message = map_to_msg(semantic_map, include_images=False)
    assert all(len(i.data) == 0 for lm in message.landmarks for i in lm.images)
    assert images_from_msg(message) == {}
    assert map_from_msg(message) == semantic_map


def test_landmark_filter(city: Path) -> None:
    semantic_map = load_map(city)
    wanted = list(semantic_map.landmarks)[:2]
    message = map_to_msg(semantic_map, include_images=False, landmark_ids=wanted)
    assert [lm.id for lm in message.landmarks] == wanted
    assert len(message.waypoints) == len(semantic_map.waypoints)
    with pytest.raises(MapError, match="unknown landmark ids: nope"):
        map_to_msg(semantic_map, include_images=False, landmark_ids=["nope"])
