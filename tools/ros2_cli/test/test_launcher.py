"""bin/ros2 enforces the network rule before anything starts ROS 2."""

from __future__ import annotations

import subprocess

from ros2_cli_harness import ROS2, ros2_environment


def _run(environment: dict[str, str], *arguments: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(ROS2), *arguments], env=environment, capture_output=True,
                          text=True, timeout=30, check=False)


def test_refuses_a_discovery_range_beyond_localhost() -> None:
    environment = ros2_environment()
    environment['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'
    result = _run(environment, 'topic', 'list')
    assert result.returncode == 2
    assert "ROS_AUTOMATIC_DISCOVERY_RANGE is 'SUBNET'" in result.stderr


def test_refuses_a_missing_fast_dds_profile() -> None:
    environment = ros2_environment()
    environment['FASTRTPS_DEFAULT_PROFILES_FILE'] = '/nonexistent/profile.xml'
    result = _run(environment, 'topic', 'list')
    assert result.returncode == 2
    assert 'loopback-only Fast DDS profile' in result.stderr


def test_fills_in_the_network_rule_when_unset() -> None:
    environment = ros2_environment()
    del environment['ROS_AUTOMATIC_DISCOVERY_RANGE']
    del environment['FASTRTPS_DEFAULT_PROFILES_FILE']
    # A ROS-starting verb that finishes fast: nobody serves this service, so it times out.
    result = _run(environment, 'service', 'call', '/ros2_cli_test/launcher', 'std_srvs/srv/Empty',
                  '--wait-timeout', '0')
    assert result.returncode == 1, result.stderr
    assert "service '/ros2_cli_test/launcher' is not available" in result.stderr


def test_help_and_usage_errors() -> None:
    assert _run(ros2_environment(), '--help').returncode == 0
    usage = _run(ros2_environment(), 'topic', 'pub')
    assert usage.returncode == 2
    assert 'the following arguments are required: topic_name, message_type' in usage.stderr
