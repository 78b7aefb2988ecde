"""The network rule for these tests: a ROS domain of this run's own, loopback only.

Set before any test module imports rclpy. LANG2LTL2_TEST_DOMAIN_ID pins the domain id (as the
repository-wide conftest does); otherwise it comes from the process id (1..100).
"""

from __future__ import annotations

import os
from pathlib import Path

TEST_DOMAIN_ID = int(os.environ.get("LANG2LTL2_TEST_DOMAIN_ID", 1 + os.getpid() % 100))
os.environ["ROS_DOMAIN_ID"] = str(TEST_DOMAIN_ID)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
_PROFILE = Path(__file__).resolve().parents[4] / "config" / "fastdds_loopback.xml"
if _PROFILE.is_file():
    os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(_PROFILE)
