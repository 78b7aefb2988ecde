"""Rendered street-level images: storefronts (sign text, facade colour) and image-only objects.

Where no real photos are available offline, the city builder draws them with OpenCV so that the
facts are in the pixels (the sign's text, the facade's colour, the object's shape and colour).
:func:`save_storefront_image` and :func:`save_object_image` write the image only: the benchmark
cities take their captions from the pixels (:mod:`semantic_map.core.captioning`), never from the
parameters the image was drawn with; what they drew is their own record, :class:`DrawnFacts`.
:func:`write_storefront_image` and :func:`write_object_image` also return a
Caption(source="rendered") that states the drawn facts in words (no city builder uses them).
Everything is deterministic: the same name gives the same colour and the same bytes.
"""

from __future__ import annotations

import unicodedata
import zlib
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from semantic_map.core.model import Caption, ImageRef

__all__ = [
    "COLOURS",
    "IMAGE_SIZE",
    "OBJECT_KINDS",
    "RENDERED_SOURCE",
    "DrawnFacts",
    "RenderedImage",
    "facade_colour_for",
    "render_object",
    "render_storefront",
    "save_drawn_image",
    "save_object_image",
    "save_storefront_image",
    "write_object_image",
    "write_storefront_image",
]

#: Width and height of rendered images in pixels.
IMAGE_SIZE = (160, 120)
RENDERED_SOURCE = "rendered"

#: Colour names and their BGR values (OpenCV order).
COLOURS: dict[str, tuple[int, int, int]] = {
    "red": (40, 40, 210),
    "yellow": (40, 220, 240),
    "blue": (200, 90, 30),
    "green": (60, 160, 40),
    "white": (245, 245, 245),
    "black": (30, 30, 30),
    "orange": (20, 140, 250),
    "purple": (150, 50, 130),
    "grey": (140, 140, 140),
    "brown": (40, 75, 120),
}
_FACADE_COLOURS = ("red", "yellow", "blue", "green", "white", "orange", "purple", "brown", "grey")

#: Object kinds the renderer can draw, with the word used in captions.
OBJECT_KINDS: dict[str, str] = {
    "car": "car",
    "bicycle": "bicycle",
    "bench": "bench",
    "dumpster": "dumpster",
    "trash_can": "trash can",
    "fire_hydrant": "fire hydrant",
    "scooter": "scooter",
    "mailbox": "mailbox",
    "chair": "chair",
    "bicycle_rack": "bicycle rack",
}


@dataclass(frozen=True)
class RenderedImage:
    """An image written into a map folder, with its reference and caption."""

    image: ImageRef
    caption: Caption


@dataclass(frozen=True)
class DrawnFacts:
    """What a city builder drew into one landmark's image: its record, kept out of the map.

    ``image_kind`` is "object" (``object_kind`` painted ``colour``) or "storefront" (a facade of
    ``colour`` with a sign reading ``sign_text``). The builders keep it
    (:func:`semantic_map.core.cities.drawn_facts`) as the evaluation's truth about the pixels.
    """

    image_kind: str
    colour: str
    object_kind: str = ""
    sign_text: str = ""


def _ascii(text: str) -> str:
    return unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")


def facade_colour_for(name: str) -> str:
    """Return the facade colour name of a storefront, chosen deterministically from its name."""
    return _FACADE_COLOURS[zlib.crc32(name.encode("utf-8")) % len(_FACADE_COLOURS)]


def _canvas(size: tuple[int, int] = IMAGE_SIZE) -> np.ndarray:
    width, height = size
    image = np.zeros((height, width, 3), np.uint8)
    image[: height * 2 // 3] = (235, 215, 190)  # sky / back wall
    image[height * 2 // 3 :] = (150, 150, 150)  # pavement
    cv2.line(image, (0, height * 2 // 3), (width, height * 2 // 3), (110, 110, 110), 1)
    return image


def _fit_text(image: np.ndarray, text: str, box: tuple[int, int, int, int],
              colour: tuple[int, int, int]) -> None:
    """Draw ``text`` centred in box (x0, y0, x1, y1), on up to two lines, as large as fits."""
    x0, y0, x1, y1 = box
    font = cv2.FONT_HERSHEY_SIMPLEX
    words = text.split() or [""]
    best: tuple[float, list[str]] | None = None
    splits = [[" ".join(words)]] + [
        [" ".join(words[:cut]), " ".join(words[cut:])] for cut in range(1, len(words))
    ]
    for lines in splits:
        scale = 1.0
        for line in lines:
            (w, h), _ = cv2.getTextSize(line, font, 1.0, 1)
            scale = min(scale, (x1 - x0 - 6) / max(w, 1), (y1 - y0 - 4) / len(lines) / max(h, 1)
                        / 1.5)
        if best is None or scale > best[0] + 1e-6:
            best = (scale, lines)
    assert best is not None
    scale, lines = best
    scale = max(scale, 0.25)
    thickness = 1
    line_height = (y1 - y0) / len(lines)
    for index, line in enumerate(lines):
        (w, h), _ = cv2.getTextSize(line, font, scale, thickness)
        x = x0 + (x1 - x0 - w) // 2
        y = int(y0 + line_height * index + (line_height + h) / 2)
        cv2.putText(image, line, (x, y), font, scale, colour, thickness, cv2.LINE_AA)


def render_storefront(name: str, facade_colour: str, size: tuple[int, int] = IMAGE_SIZE
                      ) -> np.ndarray:
    """Return a BGR image of a storefront: a facade of the colour, a sign reading ``name``."""
    width, height = size
    image = _canvas(size)
    facade = COLOURS[facade_colour]
    cv2.rectangle(image, (8, 6), (width - 9, height * 2 // 3 + 4), facade, -1)
    cv2.rectangle(image, (8, 6), (width - 9, height * 2 // 3 + 4), (60, 60, 60), 1)
    sign = (12, 10, width - 13, 10 + height // 4)
    light_facade = sum(facade) > 450
    sign_colour = (40, 40, 40) if light_facade else (250, 250, 250)
    text_colour = (250, 250, 250) if light_facade else (20, 20, 20)
    cv2.rectangle(image, sign[:2], sign[2:], sign_colour, -1)
    _fit_text(image, _ascii(name), sign, text_colour)
    door_top = sign[3] + 8
    cv2.rectangle(image, (width // 2 - 12, door_top), (width // 2 + 12, height * 2 // 3 + 4),
                  (60, 50, 40), -1)
    for x in (18, width - 58):
        cv2.rectangle(image, (x, door_top), (x + 40, door_top + 28), (200, 170, 120), -1)
        cv2.rectangle(image, (x, door_top), (x + 40, door_top + 28), (60, 60, 60), 1)
    return image


def render_object(kind: str, colour: str, size: tuple[int, int] = IMAGE_SIZE) -> np.ndarray:
    """Return a BGR image of one street object (``OBJECT_KINDS``) painted ``colour``."""
    if kind not in OBJECT_KINDS:
        raise ValueError(f"unknown object kind '{kind}'; known: {', '.join(OBJECT_KINDS)}")
    if colour not in COLOURS:
        raise ValueError(f"unknown colour '{colour}'; known: {', '.join(COLOURS)}")
    width, height = size
    image = _canvas(size)
    paint = COLOURS[colour]
    dark = (25, 25, 25)
    ground = height * 5 // 6
    cx = width // 2
    if kind == "car":
        cv2.rectangle(image, (20, ground - 38), (width - 20, ground - 12), paint, -1)
        cabin = np.array([[45, ground - 38], [60, ground - 60], [105, ground - 60],
                          [120, ground - 38]], np.int32)
        cv2.fillPoly(image, [cabin], paint)
        cv2.fillPoly(image, [np.array([[62, ground - 40], [70, ground - 55], [100, ground - 55],
                                       [108, ground - 40]], np.int32)], (230, 200, 160))
        for x in (45, width - 45):
            cv2.circle(image, (x, ground - 10), 11, dark, -1)
            cv2.circle(image, (x, ground - 10), 4, (180, 180, 180), -1)
    elif kind == "bicycle":
        back, front = (cx - 32, ground - 18), (cx + 32, ground - 18)
        for wheel in (back, front):
            cv2.circle(image, wheel, 17, dark, 3)
        seat, handle, crank = (cx - 12, ground - 50), (cx + 22, ground - 54), (cx, ground - 18)
        for a, b in ((back, crank), (back, seat), (seat, crank), (crank, handle),
                     (seat, handle), (handle, front)):
            cv2.line(image, a, b, paint, 4)
        cv2.line(image, (seat[0] - 7, seat[1] - 3), (seat[0] + 7, seat[1] - 3), dark, 3)
    elif kind == "bench":
        cv2.rectangle(image, (25, ground - 30), (width - 25, ground - 24), paint, -1)
        cv2.rectangle(image, (25, ground - 52), (width - 25, ground - 40), paint, -1)
        for x in (32, width - 38):
            cv2.rectangle(image, (x, ground - 52), (x + 5, ground), dark, -1)
    elif kind == "dumpster":
        body = np.array([[30, ground - 45], [width - 30, ground - 45], [width - 38, ground],
                         [38, ground]], np.int32)
        cv2.fillPoly(image, [body], paint)
        cv2.rectangle(image, (26, ground - 52), (width - 26, ground - 45), dark, -1)
        for x in (45, width - 45):
            cv2.circle(image, (x, ground + 3), 4, dark, -1)
    elif kind == "trash_can":
        cv2.rectangle(image, (cx - 18, ground - 50), (cx + 18, ground), paint, -1)
        cv2.ellipse(image, (cx, ground - 52), (22, 6), 0, 0, 360, dark, -1)
        for x in (cx - 9, cx, cx + 9):
            cv2.line(image, (x, ground - 44), (x, ground - 6), dark, 1)
    elif kind == "fire_hydrant":
        cv2.rectangle(image, (cx - 12, ground - 48), (cx + 12, ground), paint, -1)
        cv2.ellipse(image, (cx, ground - 48), (14, 10), 0, 180, 360, paint, -1)
        cv2.rectangle(image, (cx - 22, ground - 34), (cx + 22, ground - 26), paint, -1)
        cv2.rectangle(image, (cx - 16, ground - 4), (cx + 16, ground), dark, -1)
    elif kind == "scooter":
        cv2.line(image, (cx - 35, ground - 10), (cx + 25, ground - 10), paint, 6)
        cv2.line(image, (cx + 25, ground - 10), (cx + 30, ground - 62), paint, 4)
        cv2.line(image, (cx + 20, ground - 62), (cx + 40, ground - 62), dark, 3)
        for x in (cx - 35, cx + 27):
            cv2.circle(image, (x, ground - 6), 7, dark, -1)
    elif kind == "mailbox":
        cv2.rectangle(image, (cx - 3, ground - 30), (cx + 3, ground), dark, -1)
        cv2.rectangle(image, (cx - 25, ground - 60), (cx + 25, ground - 30), paint, -1)
        cv2.ellipse(image, (cx, ground - 60), (25, 10), 0, 180, 360, paint, -1)
        cv2.rectangle(image, (cx - 12, ground - 50), (cx + 12, ground - 46), dark, -1)
    elif kind == "chair":
        cv2.rectangle(image, (cx - 22, ground - 34), (cx + 22, ground - 27), paint, -1)
        cv2.rectangle(image, (cx + 16, ground - 72), (cx + 22, ground - 27), paint, -1)
        cv2.rectangle(image, (cx + 8, ground - 72), (cx + 22, ground - 52), paint, -1)
        for x in (cx - 22, cx + 17):
            cv2.line(image, (x + 2, ground - 27), (x + 2, ground), dark, 3)
    elif kind == "bicycle_rack":
        cv2.line(image, (18, ground), (width - 18, ground), dark, 3)
        for x in range(26, width - 30, 27):
            cv2.ellipse(image, (x + 10, ground - 28), (10, 28), 0, 180, 360, paint, 4)
            cv2.line(image, (x, ground - 28), (x, ground), paint, 4)
            cv2.line(image, (x + 20, ground - 28), (x + 20, ground), paint, 4)
    return image


def _write(image: np.ndarray, map_folder: Path, relative: str) -> None:
    target = map_folder / relative
    target.parent.mkdir(parents=True, exist_ok=True)
    extension = ".jpg" if relative.lower().endswith((".jpg", ".jpeg")) else ".png"
    params = [cv2.IMWRITE_PNG_COMPRESSION, 9] if extension == ".png" else [
        cv2.IMWRITE_JPEG_QUALITY, 85]
    ok, encoded = cv2.imencode(extension, image, params)
    if not ok:
        raise OSError(f"OpenCV could not encode {target}")
    target.write_bytes(encoded.tobytes())


def save_storefront_image(map_folder: str | Path, landmark_id: str, name: str,
                          facade_colour: str | None = None) -> ImageRef:
    """Render the storefront of ``name`` into ``map_folder/images/<landmark_id>.png``.

    The facade is ``facade_colour`` (default :func:`facade_colour_for`); returns the image
    reference (kind "storefront") and writes no caption.
    """
    colour = facade_colour or facade_colour_for(name)
    relative = f"images/{landmark_id}.png"
    _write(render_storefront(name, colour), Path(map_folder), relative)
    return ImageRef(relative, "storefront")


def save_object_image(map_folder: str | Path, landmark_id: str, kind: str, colour: str
                      ) -> ImageRef:
    """Render a ``colour`` ``kind`` into ``map_folder/images/<landmark_id>.png`` (kind "object").

    Returns the image reference and writes no caption.
    """
    relative = f"images/{landmark_id}.png"
    _write(render_object(kind, colour), Path(map_folder), relative)
    return ImageRef(relative, "object")



def save_drawn_image(map_folder: str | Path, landmark_id: str, drawn: DrawnFacts) -> ImageRef:
    """Render what a builder's record says was drawn (an object or a storefront)."""
    if drawn.image_kind == "object":
        return save_object_image(map_folder, landmark_id, drawn.object_kind, drawn.colour)
    return save_storefront_image(map_folder, landmark_id, drawn.sign_text, drawn.colour)

def write_storefront_image(map_folder: str | Path, landmark_id: str, name: str,
                           facade_colour: str | None = None) -> RenderedImage:
    """Render the storefront of ``name`` (:func:`save_storefront_image`), with a caption.

    Returns the image reference and a rendered caption stating the facade colour and the sign
    text, the facts the picture shows.
    """
    colour = facade_colour or facade_colour_for(name)
    image = save_storefront_image(map_folder, landmark_id, name, colour)
    caption = Caption(f"A storefront with a {colour} facade and a sign reading '{name}'.",
                      RENDERED_SOURCE)
    return RenderedImage(image, caption)


def write_object_image(map_folder: str | Path, landmark_id: str, kind: str, colour: str
                       ) -> RenderedImage:
    """Render a ``colour`` ``kind`` (:func:`save_object_image`), with a caption.

    Returns the image reference and a rendered caption ("A red bicycle on the sidewalk.").
    """
    image = save_object_image(map_folder, landmark_id, kind, colour)
    article = "An" if colour[0] in "aeiou" else "A"
    caption = Caption(f"{article} {colour} {OBJECT_KINDS[kind]} on the sidewalk.",
                      RENDERED_SOURCE)
    return RenderedImage(image, caption)
