"""Importing the cores never imports rclpy or message packages."""

import subprocess
import sys

CORE_MODULES = [
    "semantic_map.core.model", "semantic_map.core.ids", "semantic_map.core.errors",
    "semantic_map.core.storage", "semantic_map.core.graph", "semantic_map.core.paths",
    "semantic_map.core.lang2ltl_layout", "semantic_map.core.render_images",
    "semantic_map.core.cities", "semantic_map.core.osm_import", "semantic_map.cli",
    "semantic_map.core.graphnav_import",
]


def test_core_does_not_import_rclpy() -> None:
    code = (
        "import sys\n"
        + "".join(f"import {module}\n" for module in CORE_MODULES)
        + "bad = sorted(m for m in sys.modules if m == 'rclpy' or m.startswith('rclpy.')"
        " or m.endswith('_msgs') or '_msgs.' in m)\n"
        "print(','.join(bad))\n"
        "sys.exit(1 if bad else 0)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, f"core imported ROS modules: {result.stdout}{result.stderr}"
