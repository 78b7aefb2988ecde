"""Launch the Lang2LTL-2 node graph in a full ROS 2 install.

Run as `ros2 launch lang2ltl2_grounding lang2ltl2.launch.py [map_path:=DIR]`. Thin on
purpose: the node list and parameters come from config/graph.yaml, the same file the
project's own launcher (`make up`) reads, so both start the same graph.
"""

from pathlib import Path

import yaml
from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    """Return one Node action per entry of config/graph.yaml."""
    share = Path(get_package_share_directory("lang2ltl2_grounding"))
    graph = yaml.safe_load((share / "config" / "graph.yaml").read_text())
    actions = [DeclareLaunchArgument("map_path", default_value="", description="map folder")]
    for entry in graph["nodes"]:
        parameters = dict(entry.get("parameters", {}))
        if entry["name"] == "map_server":
            parameters["map_path"] = LaunchConfiguration("map_path")
        actions.append(Node(
            package=entry["package"], executable=entry["executable"], name=entry["name"],
            parameters=[parameters] if parameters else [], output="screen"))
    return LaunchDescription(actions)
