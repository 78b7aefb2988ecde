"""Node-tier fixtures of the grounding package's tests.

The network rule (own ROS_DOMAIN_ID per run, loopback-only Fast DDS, localhost discovery) is
set for every test run by the repository's conftest.py before rclpy is imported; that file
also gives the ``context`` fixture (a private rclpy context in the run's domain).
"""

from __future__ import annotations

import os
import sys
import threading
from collections.abc import Callable
from typing import Any

import pytest

# Helper modules of these tests (spg_city_support.py) import by name under importlib mode.
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


def _call_service(client: Any, request: Any, timeout: float = 20.0) -> Any:
    future = client.call_async(request)
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    assert done.wait(timeout), f"no answer from {client.srv_name}"
    return future.result()


@pytest.fixture()
def call_service() -> Callable[..., Any]:
    """Call a service from a client spun by another thread; fail the test on no answer."""
    return _call_service
