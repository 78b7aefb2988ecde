"""Rendered images carry their facts in the pixels: colour and shape, sign text."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from semantic_map.core.render_images import (
    COLOURS,
    OBJECT_KINDS,
    facade_colour_for,
    render_object,
    render_storefront,
    write_object_image,
    write_storefront_image,
)


def _colour_pixels(image: np.ndarray, colour: str) -> int:
    target = np.array(COLOURS[colour], np.int16)
    return int((np.abs(image.astype(np.int16) - target).sum(axis=2) < 30).sum())


@pytest.mark.parametrize("kind", sorted(OBJECT_KINDS))
def test_object_colour_in_pixels(kind: str) -> None:
    red, yellow = render_object(kind, "red"), render_object(kind, "yellow")
    assert _colour_pixels(red, "red") > 100
    assert _colour_pixels(yellow, "yellow") > 100
    assert _colour_pixels(red, "yellow") == 0
    assert not np.array_equal(red, yellow)


def test_shapes_differ_between_kinds() -> None:
    masks = {kind: (np.abs(render_object(kind, "blue").astype(int)
                           - np.array(COLOURS["blue"])).sum(axis=2) < 30)
             for kind in OBJECT_KINDS}
    kinds = sorted(masks)
    for index, a in enumerate(kinds):
        for b in kinds[index + 1:]:
            overlap = (masks[a] & masks[b]).sum() / max((masks[a] | masks[b]).sum(), 1)
            assert overlap < 0.9, (a, b)


def test_storefront_facade_and_sign() -> None:
    green = render_storefront("Panera Bread", "green")
    assert _colour_pixels(green, "green") > 2000
    plain = render_storefront("", "green")
    sign = (slice(10, 40), slice(12, 147))
    assert (np.abs(green[sign].astype(int) - plain[sign].astype(int)).sum(axis=2) > 100).sum() > 50
    assert not np.array_equal(render_storefront("Panera Bread", "green"),
                              render_storefront("Panera Brea", "green"))


def test_written_images_and_captions(tmp_path) -> None:
    rendered = write_object_image(tmp_path, "red_bicycle", "bicycle", "red")
    assert rendered.image.path == "images/red_bicycle.png" and rendered.image.kind == "object"
    assert rendered.caption.text == "A red bicycle on the sidewalk."
    assert rendered.caption.source == "rendered"
    image = cv2.imread(str(tmp_path / rendered.image.path))
    assert image.shape == (120, 160, 3)
    store = write_storefront_image(tmp_path, "panera_bread", "Panera Bread")
    colour = facade_colour_for("Panera Bread")
    assert f"{colour} facade" in store.caption.text and "'Panera Bread'" in store.caption.text
    assert _colour_pixels(cv2.imread(str(tmp_path / store.image.path)), colour) > 1000
