"""Launch the Lang2LTL-2 node graph in a full ROS 2 install.

Run as `ros2 launch lang2ltl2_grounding lang2ltl2.launch.py [map_path:=DIR] [namespace:=spot1]
[respawn:=false]`.
Thin on purpose: the node list comes from config/graph.yaml and each node loads the
ros__parameters file it names there (its package's config/), the same files the project's own
launcher (`make up`) passes, so both start the same graph with the same parameters. With a
namespace, every topic, service and action of the graph lives under it. A node that dies is
started again after a second (``respawn``, on by default, as in the project's launcher).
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
    actions = [
        DeclareLaunchArgument("map_path", default_value="",
                              description="map folder; empty: the bundled boston map"),
        DeclareLaunchArgument("namespace", default_value="",
                              description="namespace of the whole graph (one robot), e.g. spot1"),
        DeclareLaunchArgument("respawn", default_value="true",
                              description="start a node again when it dies (true or false)"),
    ]
    for entry in graph["nodes"]:
        config = Path(get_package_share_directory(entry["package"])) / "config"
        parameters: list = [str(config / entry["parameters"])]
        if entry["name"] == "map_server":
            parameters.append({"map_path": LaunchConfiguration("map_path")})
        actions.append(Node(
            package=entry["package"], executable=entry["executable"], name=entry["name"],
            namespace=LaunchConfiguration("namespace"), parameters=parameters,
            output="screen", respawn=LaunchConfiguration("respawn"), respawn_delay=1.0))
    return LaunchDescription(actions)
