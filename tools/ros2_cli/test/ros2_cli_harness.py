"""Test helpers: an own ROS domain per test run, loopback-only, and a way to run our ros2."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

CLI_ROOT = Path(__file__).resolve().parents[1]
REPO_ROOT = CLI_ROOT.parents[1]
ROS2 = CLI_ROOT / 'bin' / 'ros2'
if str(CLI_ROOT) not in sys.path:
    sys.path.insert(0, str(CLI_ROOT))

#: A domain of this test run's own (1..100 from the pid, as the repository's conftest.py picks
#: it), unless LANG2LTL2_TEST_DOMAIN_ID pins one.
DOMAIN_ID = int(os.environ.get('LANG2LTL2_TEST_DOMAIN_ID', (os.getpid() % 100) + 1))
NETWORK_ENVIRONMENT = {
    'ROS_DOMAIN_ID': str(DOMAIN_ID),
    'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
    'FASTRTPS_DEFAULT_PROFILES_FILE': str(REPO_ROOT / 'config' / 'fastdds_loopback.xml'),
}
# This process's own rclpy contexts obey the network rule too.
os.environ.update(NETWORK_ENVIRONMENT)


def ros2_environment() -> dict[str, str]:
    """The environment a ros2 subprocess of these tests runs with."""
    environment = dict(os.environ)
    environment.update(NETWORK_ENVIRONMENT)
    environment['PYTHONUNBUFFERED'] = '1'
    return environment


def run_ros2(*arguments: str, timeout: float = 30.0) -> subprocess.CompletedProcess[str]:
    """Run our ``ros2`` with ``arguments``; return the finished process (text output)."""
    return subprocess.run([str(ROS2), *arguments], env=ros2_environment(), capture_output=True,
                          text=True, timeout=timeout, check=False)


def start_ros2(*arguments: str) -> subprocess.Popen[str]:
    """Start our ``ros2`` in the background (stdout and stderr piped, text)."""
    return subprocess.Popen([str(ROS2), *arguments], env=ros2_environment(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


class RosHarness:
    """A private rclpy context and node in this domain, spun on a background thread."""

    def __init__(self) -> None:
        import rclpy
        from lang2ltl2_ros.spinning import spinning
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=DOMAIN_ID)
        self.node = rclpy.create_node(f'ros2_cli_test_{os.getpid()}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._spinning = spinning(self.executor)
        self._spinning.__enter__()

    def wait_for(self, condition: Callable[[], Any], timeout: float = 15.0) -> bool:
        """Poll ``condition`` until it is true or ``timeout`` passes."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if condition():
                return True
            time.sleep(0.05)
        return bool(condition())

    def close(self) -> None:
        import rclpy

        self._spinning.__exit__(None, None, None)  # loop joined, then the executor shut down
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
