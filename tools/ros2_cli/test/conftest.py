"""Fixtures of the ros2 command's tests (helpers live in ros2_cli_harness.py)."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from ros2_cli_harness import RosHarness  # noqa: E402


@pytest.fixture
def ros() -> Iterator[RosHarness]:
    """A private rclpy context and node for one test, in the test run's own domain."""
    harness = RosHarness()
    try:
        yield harness
    finally:
        harness.close()
