"""Fixtures of lang2ltl2_ros's tests."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest
import rclpy


@pytest.fixture()
def context() -> Iterator[rclpy.context.Context]:
    """A private rclpy context in this test run's own domain."""
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    yield ctx
    rclpy.try_shutdown(context=ctx)
