"""Captions from pixels: OCR of sign text, colour and shape cues, stored with their source."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from semantic_map.cli import main as map_main
from semantic_map.core.captioning import (
    ColourCaptioner,
    OcrCaptioner,
    ShapeCaptioner,
    caption_map,
    caption_semantic_map,
    colour_name,
    decode_image,
    dominant_colours,
    make_captioners,
    restore_spaces,
    shape_cues,
)
from semantic_map.core.cities import build_city, drawn_facts
from semantic_map.core.errors import MapError
from semantic_map.core.model import Caption
from semantic_map.core.render_images import COLOURS, render_object, render_storefront
from semantic_map.core.storage import load_map, save_map


@pytest.fixture(scope="module")
def ocr() -> OcrCaptioner:
    return OcrCaptioner()


@pytest.mark.parametrize("name", ["Panera Bread", "Starbucks", "The Cheesecake Factory",
                                  "Joe's Pizza & Pasta", "Wells Fargo Bank"])
def test_ocr_reads_the_sign(ocr: OcrCaptioner, name: str) -> None:
    captions = ocr.caption(render_storefront(name, "blue"), "storefront")
    assert captions == [Caption(f"a sign reading '{name}'", "ocr:rapidocr")]


def test_ocr_finds_no_text_on_an_object(ocr: OcrCaptioner) -> None:
    assert ocr.caption(render_object("bench", "green"), "object") == []


def test_ocr_boxes_become_lines_read_left_to_right() -> None:
    def box(x: float, y: float, width: float = 40, height: float = 12) -> list[list[float]]:
        return [[x, y], [x + width, y], [x + width, y + height], [x, y + height]]

    reader = OcrCaptioner()
    reader._engine = lambda image: ([  # a fake engine: boxes out of order, one unsure
        (box(60, 11), "Bread", 0.97), (box(10, 10), "Panera", 0.99),
        (box(10, 40), "OPEN", 0.95), (box(90, 40), "x7", 0.3)], 0.0)
    assert reader.read(np.zeros((60, 160, 3), np.uint8)) == ["Panera Bread", "OPEN"]
    assert reader.caption(np.zeros((60, 160, 3), np.uint8))[0].text == (
        "a sign reading 'Panera Bread OPEN'")


def test_restore_spaces() -> None:
    assert restore_spaces("TheCheesecakeFactory") == "The Cheesecake Factory"
    assert restore_spaces("Joe'sPizza&Pasta") == "Joe's Pizza & Pasta"
    assert restore_spaces("  Wells  Fargo ") == "Wells Fargo"
    assert restore_spaces("IKEA") == "IKEA"


@pytest.mark.parametrize("colour", sorted(COLOURS))
def test_colour_names_of_the_palette(colour: str) -> None:
    pixel = np.array([[COLOURS[colour]]], np.uint8)
    hue, saturation, value = cv2.cvtColor(pixel, cv2.COLOR_BGR2HSV)[0, 0]
    assert colour_name(float(hue), float(saturation), float(value)) == colour


@pytest.mark.parametrize("kind", ["car", "dumpster", "fire_hydrant", "mailbox", "bicycle_rack"])
@pytest.mark.parametrize("colour", ["red", "yellow", "blue", "green", "purple"])
def test_dominant_colour_of_solid_objects(kind: str, colour: str) -> None:
    assert dominant_colours(render_object(kind, colour))[0][0] == colour


@pytest.mark.parametrize("colour", ["red", "blue", "orange"])
def test_painted_frame_objects_name_their_paint(colour: str) -> None:
    for kind in ("bicycle", "bench", "scooter", "chair"):
        assert colour in {name for name, _ in dominant_colours(render_object(kind, colour))}


def test_colour_caption_names_the_image_kind() -> None:
    caption = ColourCaptioner().caption(render_storefront("Starbucks", "green"), "storefront")
    assert caption[0].source == "opencv:colour"
    assert caption[0].text.startswith("a storefront coloured") and "green" in caption[0].text
    assert ColourCaptioner().caption(np.full((60, 80, 3), 128, np.uint8)) == []


def test_shape_cues_tell_the_outlines_apart() -> None:
    car, bicycle = shape_cues(render_object("car", "red")), shape_cues(render_object("bicycle",
                                                                                      "red"))
    chair, bench = shape_cues(render_object("chair", "red")), shape_cues(render_object("bench",
                                                                                        "red"))
    assert car and bicycle and chair and bench
    assert car.round_parts == 2 and car.round_parts_low and car.solidity > bicycle.solidity
    assert bicycle.round_parts == 2 and bicycle.aspect > 1.6
    assert bench.round_parts == 0 and chair.aspect < 0.7 < bench.aspect
    text = ShapeCaptioner().caption(render_object("car", "blue"), "object")[0].text
    assert "two round parts" in text and "solid" in text
    assert ShapeCaptioner().caption(render_storefront("Starbucks", "green"), "storefront") == []


def test_decode_image_rejects_what_is_not_an_image() -> None:
    with pytest.raises(ValueError, match="broken.png: not an image"):
        decode_image(b"not a png", "broken.png")


def test_make_captioners_names_the_unknown() -> None:
    assert [c.source for c in make_captioners(["colour", "shape"])] == [
        "opencv:colour", "opencv:shape"]
    with pytest.raises(ValueError, match="no captioner 'nonsense' is installed"):
        make_captioners(["nonsense"])
    with pytest.raises(ValueError, match="no captioner named"):
        make_captioners([" "])


def test_city_images_carry_no_builder_text(tmp_path: Path) -> None:
    semantic_map = build_city("city1", tmp_path / "city1")
    facts = drawn_facts("city1")
    objects = [lm for lm in semantic_map.landmarks.values() if not lm.name]
    assert objects and all(lm.tags == {} and lm.captions == () and lm.images for lm in objects)
    assert all(lm.captions == () for lm in semantic_map.landmarks.values())
    assert {lm.id for lm in objects} == {i for i, f in facts.items() if f.image_kind == "object"}
    stores = {i for i, f in facts.items() if f.image_kind == "storefront"}
    assert stores == {lm.id for lm in semantic_map.landmarks.values() if lm.name and lm.images}
    document = (tmp_path / "city1" / "map.json").read_text(encoding="utf-8")
    assert "bicycle" not in document.replace("red_bicycle", "").replace("yellow_bicycle", "")
    assert '"colour"' not in document and '"object":' not in document


def test_caption_map_keeps_other_sources_and_replaces_its_own(tmp_path: Path) -> None:
    folder = tmp_path / "city1"
    build_city("city1", folder)
    semantic_map = load_map(folder)
    remote = Caption("A red bicycle leaning on a post.", "remote:test-vlm")
    semantic_map.landmarks["red_bicycle"] = type(semantic_map.landmarks["red_bicycle"])(
        **{**semantic_map.landmarks["red_bicycle"].__dict__, "captions": (remote,)})
    save_map(semantic_map, folder)
    captioners = make_captioners(["colour", "shape"])
    report = caption_map(folder, captioners)
    assert report.images == 5 and report.per_source["opencv:colour"] == 5
    assert report.per_source["opencv:shape"] == 3 and report.seconds_per_image > 0
    first = load_map(folder)
    bicycle = first.landmarks["red_bicycle"]
    assert bicycle.captions[0] == remote
    assert {c.source for c in bicycle.captions} == {"remote:test-vlm", "opencv:colour",
                                                      "opencv:shape"}
    assert "red" in next(c.text for c in bicycle.captions if c.source == "opencv:colour")
    caption_map(folder, captioners)
    assert load_map(folder) == first  # a second run replaces its own captions: no duplicates
    assert first.landmarks["starbucks"].captions == ()  # no image, no caption


def test_landmark_without_images_uses_its_waypoint_images(tmp_path: Path) -> None:
    folder = tmp_path / "city1"
    semantic_map = build_city("city1", folder)
    bicycle = semantic_map.landmarks["red_bicycle"]
    waypoint = semantic_map.waypoints[bicycle.waypoint_id]
    semantic_map.waypoints[waypoint.id] = type(waypoint)(**{**waypoint.__dict__,
                                                            "images": bicycle.images})
    semantic_map.landmarks["red_bicycle"] = type(bicycle)(**{**bicycle.__dict__, "images": ()})
    captioned, report = caption_semantic_map(semantic_map, folder, [ColourCaptioner()])
    assert report.landmarks == 5
    assert "red" in captioned.landmarks["red_bicycle"].captions[0].text


def test_a_broken_or_missing_image_is_named(tmp_path: Path) -> None:
    folder = tmp_path / "city1"
    semantic_map = build_city("city1", folder)
    (folder / "images" / "blue_car.png").write_bytes(b"broken")
    with pytest.raises(MapError, match="blue_car.*not a readable"):
        caption_map(folder, [ColourCaptioner()])  # the loader's check
    with pytest.raises(MapError, match="blue_car.png: landmark 'blue_car'.*not an image"):
        caption_semantic_map(semantic_map, folder, [ColourCaptioner()])
    (folder / "images" / "blue_car.png").unlink()
    with pytest.raises(MapError, match="landmark 'blue_car': the image cannot be read"):
        caption_semantic_map(semantic_map, folder, [ColourCaptioner()])


def test_cli_build_captions_and_caption_command(tmp_path: Path, capsys) -> None:
    folder = tmp_path / "city1"
    assert map_main(["build", "--city", "city1", "-o", str(folder)]) == 0
    assert "captioned 5 images" in capsys.readouterr().out
    document = json.loads((folder / "map.json").read_text(encoding="utf-8"))
    store = next(lm for lm in document["landmarks"] if lm["id"] == "ruk_sushi_thai")
    assert {"text": "a sign reading 'Ruk Sushi & Thai'", "source": "ocr:rapidocr"} in store[
        "captions"]
    assert map_main(["caption", str(folder), "--captioners", "colour"]) == 0
    assert "opencv:colour 5" in capsys.readouterr().out
    assert map_main(["caption", str(folder), "--captioners", "remote"]) == 1
    assert "--base-url and --model" in capsys.readouterr().err
    bare = tmp_path / "bare"
    assert map_main(["build", "--city", "city1", "-o", str(bare), "--no-captions"]) == 0
    assert all(lm.captions == () for lm in load_map(bare).landmarks.values())
