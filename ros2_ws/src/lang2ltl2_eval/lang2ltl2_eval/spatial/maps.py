"""The evaluation maps of the Table 1 harness, built once into a cache folder.

:func:`load_or_build_map` keys each city's folder by a hash of the map builder's sources and
data files (:func:`map_cache_key`): the builders are deterministic, so a present folder with the
same key is the same map. Every map is captioned from its pixels by the offline captioners
(``semantic_map.core.captioning``: OCR, colour, shape), as ``lang2ltl2 map build`` does: the
builder writes no caption, so the image modality of the evaluation is what the pixels give.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Iterable
from functools import cache
from pathlib import Path
from typing import Any

from semantic_map.core.model import SemanticMap

from lang2ltl2_eval.spatial.errors import EvaluationError

__all__ = ["CITIES", "DEFAULT_MAP_CACHE", "load_or_build_map", "map_cache_key"]

#: The seven evaluation maps, in the order of the table.
CITIES: tuple[str, ...] = (
    "city1", "city2", "city3", "city4", "auckland", "blackstone", "helsinki")
#: The distributions whose versions the captions depend on (part of the cache key).
_CAPTIONING_DISTRIBUTIONS = ("rapidocr-onnxruntime", "onnxruntime", "opencv-python-headless")
#: Where built maps are kept between runs unless ``--map-cache`` says otherwise.
DEFAULT_MAP_CACHE = "~/.cache/lang2ltl2/maps"


def _hash_files(digest: Any, files: Iterable[Path], root: Path) -> None:
    for path in sorted(files):
        if path.is_file() and "__pycache__" not in path.parts:
            digest.update(path.relative_to(root).as_posix().encode())
            digest.update(hashlib.sha256(path.read_bytes()).digest())


@cache
def _builder_digest() -> str:
    """Return a hash of the map builders' sources, data files and captioning engines' versions."""
    import semantic_map

    digest = hashlib.sha256()
    package = Path(semantic_map.__file__).resolve().parent
    _hash_files(digest, package.rglob("*.py"), package)
    from semantic_map.core import paths

    for finder, pattern in ((paths.lang2ltl_data_folder, "osm_landmarks/*"),
                            (paths.osm_real_data_folder, "*")):
        with contextlib.suppress(Exception):
            folder = finder()
            _hash_files(digest, folder.glob(pattern), folder)
    # The captioners' engines: another OCR or OpenCV version may read other captions.
    from importlib.metadata import PackageNotFoundError, version

    for distribution in _CAPTIONING_DISTRIBUTIONS:
        try:
            digest.update(f"{distribution}=={version(distribution)}".encode())
        except PackageNotFoundError:
            digest.update(f"{distribution} missing".encode())
    return digest.hexdigest()


def map_cache_key(city: str) -> str:
    """Return the cache key of a city's map: the city and a hash of the builder and its data."""
    return f"{city}-{_builder_digest()[:16]}"


def _build_map(city: str, folder: Path) -> None:
    """Build a city into ``folder`` with semantic_map's builder for it."""
    from semantic_map.core.captioning import caption_map, offline_captioners
    from semantic_map.core.cities import CITIES as BENCHMARK_SPECS
    from semantic_map.core.cities import build_city

    if city in BENCHMARK_SPECS:
        build_city(city, folder)
        try:
            caption_map(folder, offline_captioners())
        except RuntimeError as error:  # the OCR engine is missing
            raise EvaluationError(f"could not caption the map of {city}: {error}") from error
        return
    # Helsinki, Auckland and Blackstone: exactly what `lang2ltl2 map build --city` runs.
    from semantic_map import cli as map_cli

    output = io.StringIO()
    try:
        with contextlib.redirect_stdout(output), contextlib.redirect_stderr(output):
            status = map_cli.main(["build", "--city", city, "-o", str(folder)])
    except SystemExit as stop:  # argparse: the map command does not know the city
        status = int(stop.code or 2)
    if status != 0:
        raise EvaluationError(
            f"'lang2ltl2 map build --city {city}' failed (exit {status}): "
            f"{output.getvalue().strip()[-600:]}")


def load_or_build_map(city: str, cache_dir: str | os.PathLike[str] = DEFAULT_MAP_CACHE,
                      log: Callable[[str], None] | None = None) -> SemanticMap:
    """Return a city's map, from ``cache_dir/<key>`` when present, else built there first.

    The folder is written under a temporary name and renamed, so an interrupted build leaves no
    half map behind. Raises EvaluationError when the builder fails.
    """
    from semantic_map.core.errors import MapBuildError, MapError
    from semantic_map.core.storage import load_map

    root = Path(cache_dir).expanduser()
    folder = root / map_cache_key(city)
    if not (folder / "map.json").is_file():
        root.mkdir(parents=True, exist_ok=True)
        started = time.perf_counter()
        staging = Path(tempfile.mkdtemp(prefix=f".{city}-", dir=root))
        try:
            _build_map(city, staging)
            if folder.exists():
                shutil.rmtree(folder)
            staging.rename(folder)
        except (MapBuildError, MapError, OSError) as error:
            raise EvaluationError(f"could not build the map of {city}: {error}") from error
        finally:
            shutil.rmtree(staging, ignore_errors=True)
        if log is not None:
            log(f"built {city} into {folder} in {time.perf_counter() - started:.1f} s")
    try:
        return load_map(folder)
    except MapError as error:
        raise EvaluationError(f"the cached map {folder} does not load ({error}); delete the "
                              "folder and run again") from error
