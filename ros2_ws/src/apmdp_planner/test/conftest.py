"""Shared fixtures: an isolated ROS domain per test run (set before any rclpy.init)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

#: A domain id of this test run's own (1..100), unless the caller chose one.
TEST_DOMAIN_ID = int(os.environ.get("APMDP_TEST_DOMAIN_ID", (os.getpid() % 100) + 1))
os.environ["ROS_DOMAIN_ID"] = str(TEST_DOMAIN_ID)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
_PROFILE = Path(__file__).resolve().parents[4] / "config" / "fastdds_loopback.xml"
if _PROFILE.exists():
    os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(_PROFILE)
