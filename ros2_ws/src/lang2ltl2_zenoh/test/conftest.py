"""Test setup of lang2ltl2_zenoh: helper modules importable, the network rule applied.

The repository conftest gives each run its own ROS_DOMAIN_ID; these defaults only matter when
this folder is run on its own from elsewhere.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
_PROFILE = Path(__file__).resolve().parents[4] / "config" / "fastdds_loopback.xml"
os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(_PROFILE))
