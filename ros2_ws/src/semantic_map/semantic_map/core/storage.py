"""The on-disk map format: one folder per map, ``map.json`` plus image files.

A map folder holds ``map.json`` (format below) and the images it names, by paths relative to the
folder (by convention under ``images/``). The format is documented for users in the package's
``docs/map_format.md``; in short::

    {"format": "semantic_map", "version": 1, "name": "boston", "frame_id": "map",
     "waypoints": [{"id": "i_0_0", "x": 0.0, "y": 0.0, "yaw": 0.0,
                    "annotations": {"street": "1st Street"},
                    "images": [{"path": "images/x.png", "kind": "snapshot"}]}],
     "edges": [{"a": "i_0_0", "b": "i_1_0", "length": 40.0}],
     "landmarks": [{"id": "panera_bread", "name": "Panera Bread", "tags": {"amenity": "fast_food"},
                    "x": 12.0, "y": 8.0, "waypoint_id": "wp_panera_bread",
                    "images": [{"path": "images/panera_bread.png", "kind": "storefront"}],
                    "captions": [{"text": "A storefront ...", "source": "rendered"}]}]}

:func:`load_map` validates everything and raises :class:`MapError` naming the file, the field
and the reason; :func:`validate_map` returns every problem as a sentence instead.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import struct
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from semantic_map.core.errors import MapError
from semantic_map.core.ids import is_landmark_id
from semantic_map.core.model import Caption, Edge, ImageRef, Landmark, SemanticMap, Waypoint

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "IMAGE_SUFFIXES",
    "MAP_FILE",
    "MAX_IMAGE_BYTES",
    "MAX_IMAGE_SIDE",
    "image_format",
    "load_map",
    "map_to_document",
    "map_from_document",
    "read_image_bytes",
    "save_map",
    "validate_map",
]

MAP_FILE = "map.json"
FORMAT_NAME = "semantic_map"
FORMAT_VERSION = 1
#: Largest image file accepted (bytes) and largest width or height (pixels).
MAX_IMAGE_BYTES = 4 * 1024 * 1024
MAX_IMAGE_SIDE = 4096
#: Accepted image file suffixes and the CompressedImage ``format`` each one has.
IMAGE_SUFFIXES = {".png": "png", ".jpg": "jpeg", ".jpeg": "jpeg"}

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


class _Problems:
    """Collects problems as ``<file>: <field>: <reason>`` sentences."""

    def __init__(self, path: Path):
        self.path = path
        self.items: list[tuple[str, str]] = []

    def add(self, field: str, reason: str) -> None:
        self.items.append((field, reason))

    def sentences(self) -> list[str]:
        return [f"{self.path}: {field}: {reason}" for field, reason in self.items]

    def raise_if_any(self) -> None:
        if self.items:
            field, reason = self.items[0]
            raise MapError(str(self.path), field, reason, self.sentences())


def image_format(path: str) -> str:
    """Return the CompressedImage format ("png" or "jpeg") of an image path, from its suffix."""
    return IMAGE_SUFFIXES.get(os.path.splitext(path)[1].lower(), "")


def _image_size(data: bytes) -> tuple[int, int] | None:
    """Return (width, height) read from a PNG or JPEG header, or None when it is neither."""
    if data.startswith(_PNG_SIGNATURE) and len(data) >= 24 and data[12:16] == b"IHDR":
        width, height = struct.unpack(">II", data[16:24])
        return int(width), int(height)
    if data.startswith(b"\xff\xd8"):
        index = 2
        while index + 4 <= len(data):
            if data[index] != 0xFF:
                index += 1
                continue
            marker = data[index + 1]
            if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7 or marker == 0xFF:
                index += 1 if marker == 0xFF else 2
                continue
            (segment_length,) = struct.unpack(">H", data[index + 2 : index + 4])
            if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
                if index + 9 > len(data):
                    return None
                height, width = struct.unpack(">HH", data[index + 5 : index + 9])
                return int(width), int(height)
            index += 2 + segment_length
    return None


def _check_image(folder: Path, resolved_folder: Path, relative: str, field: str,
                 problems: _Problems) -> None:
    """Check one image reference: inside the folder, present, PNG/JPEG, not too large."""
    if not relative:
        problems.add(field, "empty image path; give a path relative to the map folder")
        return
    if os.path.isabs(relative) or ".." in Path(relative).parts:
        problems.add(field, f"image path '{relative}' leaves the map folder; use a path "
                            "relative to the folder without '..'")
        return
    if not image_format(relative):
        problems.add(field, f"image '{relative}' is not .png, .jpg or .jpeg")
        return
    full = folder / relative
    try:
        resolved = full.resolve()
    except OSError as error:
        problems.add(field, f"image '{relative}' cannot be resolved ({error})")
        return
    if not resolved.is_relative_to(resolved_folder):
        problems.add(field, f"image path '{relative}' leaves the map folder (it resolves to "
                            f"{resolved}); keep images inside the folder")
        return
    try:
        size = full.stat().st_size
    except OSError:
        problems.add(field, f"missing image '{relative}'; add the file or remove the reference")
        return
    if not full.is_file():
        problems.add(field, f"image '{relative}' is not a file")
        return
    if size > MAX_IMAGE_BYTES:
        problems.add(field, f"image '{relative}' is too large ({size} bytes, the limit is "
                            f"{MAX_IMAGE_BYTES}); shrink or recompress it")
        return
    with open(full, "rb") as stream:
        head = stream.read(64 * 1024)
    dimensions = _image_size(head)
    if dimensions is None:
        problems.add(field, f"image '{relative}' is not a readable PNG or JPEG file")
        return
    width, height = dimensions
    if width > MAX_IMAGE_SIDE or height > MAX_IMAGE_SIDE or width == 0 or height == 0:
        problems.add(field, f"image '{relative}' is too large or empty ({width}x{height} "
                            f"pixels, the limit is {MAX_IMAGE_SIDE} per side)")


def _number(value: Any, field: str, problems: _Problems, *, minimum: float | None = None
            ) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        problems.add(field, f"expected a number, got {value!r}")
        return None
    number = float(value)
    if not math.isfinite(number):
        problems.add(field, f"expected a finite number, got {value!r}")
        return None
    if minimum is not None and number < minimum:
        problems.add(field, f"must be at least {minimum}, got {value!r}")
        return None
    return number


def _text(value: Any, field: str, problems: _Problems, *, required: bool = True) -> str | None:
    if not isinstance(value, str):
        problems.add(field, f"expected a string, got {value!r}")
        return None
    if required and not value:
        problems.add(field, "must not be empty")
        return None
    return value


def _string_dict(value: Any, field: str, problems: _Problems) -> dict[str, str]:
    if value is None:
        return {}
    if not isinstance(value, dict) or not all(
        isinstance(key, str) and isinstance(item, str) for key, item in value.items()
    ):
        problems.add(field, "expected an object of string keys to string values")
        return {}
    return dict(value)


def _images(value: Any, field: str, problems: _Problems, folder: Path | None,
            resolved_folder: Path | None) -> tuple[ImageRef, ...]:
    if value is None:
        return ()
    if not isinstance(value, list):
        problems.add(field, "expected a list of {path, kind} objects")
        return ()
    refs = []
    for index, item in enumerate(value):
        item_field = f"{field}[{index}]"
        if not isinstance(item, dict):
            problems.add(item_field, "expected an object with 'path' and 'kind'")
            continue
        path = _text(item.get("path"), f"{item_field}.path", problems)
        kind = _text(item.get("kind", "snapshot"), f"{item_field}.kind", problems)
        if path is None or kind is None:
            continue
        if folder is not None and resolved_folder is not None:
            _check_image(folder, resolved_folder, path, f"{item_field}.path", problems)
        refs.append(ImageRef(path=path, kind=kind))
    return tuple(refs)


def _list(document: dict[str, Any], key: str, problems: _Problems) -> list[Any]:
    value = document.get(key, [])
    if not isinstance(value, list):
        problems.add(key, "expected a list")
        return []
    return value


def _parse(document: Any, problems: _Problems, folder: Path | None) -> SemanticMap | None:
    """Turn a map document into a SemanticMap, adding every problem found to ``problems``."""
    if not isinstance(document, dict):
        problems.add("", "the file must hold a JSON object")
        return None
    if document.get("format", FORMAT_NAME) != FORMAT_NAME:
        problems.add("format", f"expected '{FORMAT_NAME}', got {document.get('format')!r}")
    version = document.get("version", FORMAT_VERSION)
    if version != FORMAT_VERSION:
        problems.add("version", f"this loader reads version {FORMAT_VERSION}, got {version!r}")
    map_name = _text(document.get("name", ""), "name", problems, required=False) or ""
    frame_id = _text(document.get("frame_id", "map"), "frame_id", problems) or "map"
    resolved_folder = folder.resolve() if folder is not None else None

    waypoints: dict[str, Waypoint] = {}
    for index, item in enumerate(_list(document, "waypoints", problems)):
        field = f"waypoints[{index}]"
        if not isinstance(item, dict):
            problems.add(field, "expected an object")
            continue
        waypoint_id = _text(item.get("id"), f"{field}.id", problems)
        if waypoint_id is not None:
            field = f"waypoints[{index}] ({waypoint_id})"
        x = _number(item.get("x"), f"{field}.x", problems)
        y = _number(item.get("y"), f"{field}.y", problems)
        yaw = _number(item.get("yaw", 0.0), f"{field}.yaw", problems)
        annotations = _string_dict(item.get("annotations"), f"{field}.annotations", problems)
        images = _images(item.get("images"), f"{field}.images", problems, folder,
                         resolved_folder)
        if waypoint_id is None or x is None or y is None or yaw is None:
            continue
        if waypoint_id in waypoints:
            problems.add(f"{field}.id", f"duplicate waypoint id '{waypoint_id}'; ids must be "
                                        "unique")
            continue
        waypoints[waypoint_id] = Waypoint(waypoint_id, x, y, yaw, annotations, images)

    edges: list[Edge] = []
    for index, item in enumerate(_list(document, "edges", problems)):
        field = f"edges[{index}]"
        if not isinstance(item, dict):
            problems.add(field, "expected an object with 'a', 'b' and 'length'")
            continue
        a = _text(item.get("a"), f"{field}.a", problems)
        b = _text(item.get("b"), f"{field}.b", problems)
        length = _number(item.get("length"), f"{field}.length", problems, minimum=0.0)
        bad = a is None or b is None or length is None
        for end_name, end in (("a", a), ("b", b)):
            if end is not None and end not in waypoints:
                problems.add(f"{field}.{end_name}", f"edge to unknown waypoint '{end}'; add "
                                                    "the waypoint or remove the edge")
                bad = True
        if not bad and a == b:
            problems.add(field, f"edge from waypoint '{a}' to itself; remove it")
            bad = True
        if not bad:
            edges.append(Edge(str(a), str(b), float(length)))  # type: ignore[arg-type]

    landmarks: dict[str, Landmark] = {}
    for index, item in enumerate(_list(document, "landmarks", problems)):
        field = f"landmarks[{index}]"
        if not isinstance(item, dict):
            problems.add(field, "expected an object")
            continue
        landmark_id = _text(item.get("id"), f"{field}.id", problems)
        if landmark_id is not None:
            field = f"landmarks[{index}] ({landmark_id})"
            if not is_landmark_id(landmark_id):
                problems.add(f"{field}.id", f"'{landmark_id}' is not a valid proposition "
                                            "([a-z][a-z0-9_]*); use ids.landmark_id(name)")
                landmark_id = None
        name = _text(item.get("name", ""), f"{field}.name", problems, required=False)
        tags = _string_dict(item.get("tags"), f"{field}.tags", problems)
        x = _number(item.get("x"), f"{field}.x", problems)
        y = _number(item.get("y"), f"{field}.y", problems)
        waypoint_id = _text(item.get("waypoint_id"), f"{field}.waypoint_id", problems)
        if waypoint_id is not None and waypoint_id not in waypoints:
            problems.add(f"{field}.waypoint_id", f"unknown waypoint '{waypoint_id}'; name a "
                                                 "waypoint of the map")
            waypoint_id = None
        images = _images(item.get("images"), f"{field}.images", problems, folder,
                         resolved_folder)
        captions: list[Caption] = []
        raw_captions = item.get("captions", [])
        if not isinstance(raw_captions, list):
            problems.add(f"{field}.captions", "expected a list of {text, source} objects")
            raw_captions = []
        for caption_index, caption in enumerate(raw_captions):
            caption_field = f"{field}.captions[{caption_index}]"
            if not isinstance(caption, dict):
                problems.add(caption_field, "expected an object with 'text' and 'source'")
                continue
            text = _text(caption.get("text"), f"{caption_field}.text", problems)
            source = _text(caption.get("source"), f"{caption_field}.source", problems)
            if text is not None and source is not None:
                captions.append(Caption(text, source))
        if landmark_id is None or name is None or x is None or y is None or waypoint_id is None:
            continue
        if landmark_id in landmarks:
            problems.add(f"{field}.id", f"duplicate landmark id '{landmark_id}'; ids must be "
                                        "unique (clashes get _2, _3)")
            continue
        landmarks[landmark_id] = Landmark(landmark_id, name, tags, x, y, waypoint_id, images,
                                          tuple(captions))
    if problems.items:
        return None
    return SemanticMap(name=map_name, waypoints=waypoints, edges=edges, landmarks=landmarks,
                       frame_id=frame_id)


def _image_document(images: Iterable[ImageRef]) -> list[dict[str, str]]:
    return [{"path": image.path, "kind": image.kind} for image in images]


def map_to_document(semantic_map: SemanticMap) -> dict[str, Any]:
    """Return the JSON-ready document of a map (what ``map.json`` holds)."""
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "name": semantic_map.name,
        "frame_id": semantic_map.frame_id,
        "waypoints": [
            {"id": w.id, "x": w.x, "y": w.y, "yaw": w.yaw, "annotations": dict(w.annotations),
             "images": _image_document(w.images)}
            for w in semantic_map.waypoints.values()
        ],
        "edges": [{"a": e.a, "b": e.b, "length": e.length} for e in semantic_map.edges],
        "landmarks": [
            {"id": lm.id, "name": lm.name, "tags": dict(lm.tags), "x": lm.x, "y": lm.y,
             "waypoint_id": lm.waypoint_id, "images": _image_document(lm.images),
             "captions": [{"text": c.text, "source": c.source} for c in lm.captions]}
            for lm in semantic_map.landmarks.values()
        ],
    }


def map_from_document(document: Any, source: str = "<document>") -> SemanticMap:
    """Return the map a document describes, without checking image files; raise MapError."""
    problems = _Problems(Path(source))
    semantic_map = _parse(document, problems, None)
    problems.raise_if_any()
    assert semantic_map is not None
    return semantic_map


def _read_document(folder: Path, problems: _Problems) -> Any:
    map_file = problems.path
    if not folder.is_dir():
        problems.add("", f"no map folder at {folder}; give a folder holding {MAP_FILE}")
        return None
    try:
        with open(map_file, encoding="utf-8") as stream:
            return json.load(stream)
    except FileNotFoundError:
        problems.add("", f"missing {MAP_FILE}; a map folder holds {MAP_FILE} and its images")
    except (OSError, UnicodeDecodeError) as error:
        problems.add("", f"cannot read the file ({error})")
    except json.JSONDecodeError as error:
        problems.add("", f"not valid JSON: {error.msg} at line {error.lineno} column "
                         f"{error.colno}")
    return None


def load_map(folder: str | os.PathLike[str], *, check_images: bool = True) -> SemanticMap:
    """Load and validate the map in ``folder`` (a map folder holding ``map.json``).

    Raises MapError naming the file, the field and the reason of the first problem; its
    ``problems`` lists all of them. ``check_images=False`` skips the image file checks (only for
    trusted maps; the map server always checks).
    """
    folder = Path(folder)
    problems = _Problems(folder / MAP_FILE)
    document = _read_document(folder, problems)
    problems.raise_if_any()
    semantic_map = _parse(document, problems, folder if check_images else None)
    problems.raise_if_any()
    assert semantic_map is not None
    return semantic_map


def validate_map(folder: str | os.PathLike[str]) -> list[str]:
    """Return every problem of the map in ``folder`` as a sentence; empty when the map is good."""
    folder = Path(folder)
    problems = _Problems(folder / MAP_FILE)
    document = _read_document(folder, problems)
    if not problems.items:
        _parse(document, problems, folder)
    return problems.sentences()


def _all_images(semantic_map: SemanticMap) -> list[ImageRef]:
    images = [image for waypoint in semantic_map.waypoints.values() for image in waypoint.images]
    images += [image for landmark in semantic_map.landmarks.values() for image in landmark.images]
    return images


def save_map(semantic_map: SemanticMap, folder: str | os.PathLike[str],
             image_source: str | os.PathLike[str] | None = None) -> Path:
    """Write ``semantic_map`` as ``folder/map.json`` and return that path.

    The images the map names must already be in ``folder`` (builders render them there), or in
    ``image_source``, another map folder they are copied from. The map is checked first: a map
    that would not load again raises MapError and nothing is written.
    """
    folder = Path(folder)
    document = map_to_document(semantic_map)
    problems = _Problems(folder / MAP_FILE)
    _parse(document, problems, None)
    problems.raise_if_any()
    folder.mkdir(parents=True, exist_ok=True)
    if image_source is not None and Path(image_source).resolve() != folder.resolve():
        source = Path(image_source)
        for image in _all_images(semantic_map):
            target = folder / image.path
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source / image.path, target)
    map_file = folder / MAP_FILE
    temporary = folder / f".{MAP_FILE}.tmp"
    with open(temporary, "w", encoding="utf-8") as stream:
        json.dump(document, stream, indent=1, ensure_ascii=False)
        stream.write("\n")
    os.replace(temporary, map_file)
    return map_file


def read_image_bytes(folder: str | os.PathLike[str], image: ImageRef) -> bytes:
    """Return the bytes of one image of the map in ``folder``."""
    return (Path(folder) / image.path).read_bytes()
