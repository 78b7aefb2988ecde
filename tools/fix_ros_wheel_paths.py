"""Rewrite build-machine paths baked into the ROS 2 Jazzy wheels' exported CMake files.

The ros-jazzy wheels are built in a manylinux container whose Python lives in
/opt/python/cp311-cp311; about twenty exported CMake files in the venv's share/ keep
include and site-packages paths from there, and colcon builds of interface packages fail
on them. This rewrites those paths to this venv's own (from sysconfig). Idempotent.
"""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

BUILDER_PREFIX = "/opt/python/cp311-cp311"


def replacements() -> list[tuple[str, str]]:
    """Return (builder path, local path) pairs, most specific first."""
    import numpy

    paths = sysconfig.get_paths()
    return [
        (f"{BUILDER_PREFIX}/lib/python3.11/site-packages/numpy/_core/include",
         numpy.get_include()),
        (f"{BUILDER_PREFIX}/include/python3.11", paths["include"]),
        (f"{BUILDER_PREFIX}/lib/python3.11/site-packages", paths["purelib"]),
    ]


def main() -> int:
    """Rewrite every .cmake file under <venv>/share that names the builder's paths."""
    share = Path(sys.prefix) / "share"
    changed = 0
    for path in share.rglob("*.cmake"):
        text = path.read_text(encoding="utf-8", errors="surrogateescape")
        if BUILDER_PREFIX not in text:
            continue
        new = text
        for old, local in replacements():
            new = new.replace(old, local)
        if new != text:
            path.write_text(new, encoding="utf-8", errors="surrogateescape")
            changed += 1
    print(f"fix_ros_wheel_paths: rewrote {changed} CMake file(s) under {share}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
