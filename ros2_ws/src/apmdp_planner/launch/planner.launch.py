"""Launch the planner and the simulated base with config/planner.yaml."""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    """Return the launch description of planner + sim_base."""
    config = Path(get_package_share_directory("apmdp_planner")) / "config" / "planner.yaml"
    return LaunchDescription([
        DeclareLaunchArgument("speed_mps", default_value="20.0",
                              description="walking speed of the simulated base (m/s)"),
        DeclareLaunchArgument("start_waypoint", default_value="",
                              description="start waypoint of the base; empty: the first"),
        Node(package="apmdp_planner", executable="planner_node", name="planner",
             parameters=[str(config)], output="screen"),
        Node(package="apmdp_planner", executable="sim_base_node", name="sim_base",
             parameters=[str(config), {
                 "speed_mps": LaunchConfiguration("speed_mps"),
                 "start_waypoint": LaunchConfiguration("start_waypoint")}],
             output="screen"),
    ])
