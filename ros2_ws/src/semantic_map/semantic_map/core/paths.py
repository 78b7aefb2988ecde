"""Where the maps bundled with the package live, from the source tree or an install."""

from __future__ import annotations

import os
from pathlib import Path

from semantic_map.core.errors import MapError

__all__ = ["BUNDLED_MAPS", "bundled_map_path", "bundled_maps_folder"]

#: Maps shipped in the package's ``maps/`` folder.
BUNDLED_MAPS = ("boston",)


def _candidates() -> list[Path]:
    # The package folder is ros2_ws/src/semantic_map/semantic_map/core/..; the colcon
    # --symlink-install (develop mode) imports it from the source tree, so maps/ is two levels
    # above this module's package. An ordinary install copies maps/ to share/semantic_map/maps.
    here = Path(__file__).resolve().parent
    found = [here.parent.parent / "maps"]
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            found.append(Path(prefix) / "share" / "semantic_map" / "maps")
    return found


def bundled_maps_folder() -> Path:
    """Return the folder holding the bundled maps (``maps/`` of the package)."""
    for candidate in _candidates():
        if (candidate / "boston").is_dir():
            return candidate
    raise MapError(str(_candidates()[0]), "", "the bundled maps folder is missing; rebuild the "
                   "semantic_map package or run 'lang2ltl2 map build --city boston -o DIR'")


def bundled_map_path(name: str = "boston") -> Path:
    """Return the folder of the bundled map ``name`` (only "boston" ships), checked to exist."""
    folder = bundled_maps_folder() / name
    if not (folder / "map.json").is_file():
        raise MapError(str(folder), "", f"no bundled map named '{name}'; bundled maps: "
                       f"{', '.join(BUNDLED_MAPS)}")
    return folder
