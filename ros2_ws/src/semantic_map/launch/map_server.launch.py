"""Launch the map_server with config/map_server.yaml; `map_path:=DIR` serves another map."""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    """Return the launch description of the map server."""
    config = Path(get_package_share_directory("semantic_map")) / "config" / "map_server.yaml"
    return LaunchDescription([
        DeclareLaunchArgument("map_path", default_value="",
                              description="map folder; empty: the bundled boston map"),
        Node(package="semantic_map", executable="map_server_node", name="map_server",
             parameters=[str(config), {"map_path": LaunchConfiguration("map_path")}],
             output="screen"),
    ])
