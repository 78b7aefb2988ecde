"""Repository-wide pytest setup: the network rule for every test that starts ROS 2.

Each pytest run gets a ROS_DOMAIN_ID of its own (from the run's process id, unless
LANG2LTL2_TEST_DOMAIN_ID pins one), discovery stays on localhost, and Fast DDS uses the
project's loopback-only profile. Set before any test module imports rclpy.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parent

os.environ["ROS_DOMAIN_ID"] = os.environ.get(
    "LANG2LTL2_TEST_DOMAIN_ID", str(1 + os.getpid() % 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(ROOT / "config" / "fastdds_loopback.xml")
os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")


@pytest.fixture()
def context() -> Iterator[Any]:
    """Yield a private rclpy context in this test run's own domain (rclpy imported here only)."""
    import rclpy

    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    yield ctx
    rclpy.try_shutdown(context=ctx)
