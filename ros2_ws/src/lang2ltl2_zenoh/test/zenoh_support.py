"""Loopback TCP ports for test zenoh sessions, and a polling wait.

``LANG2LTL2_TEST_ZENOH_PORTS=FIRST-LAST`` confines the tests to a port range (several runs on
one machine); otherwise the kernel picks free ports. Either way only 127.0.0.1 is used.
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Callable

_next_in_range = 0


def _is_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        # As a listener would (zenoh sets it): a port whose old connections linger is free.
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def free_port() -> int:
    """Return a TCP port on 127.0.0.1 that nothing listens on right now."""
    global _next_in_range
    span = os.environ.get("LANG2LTL2_TEST_ZENOH_PORTS", "")
    if span:
        first, _, last = span.partition("-")
        ports = list(range(int(first), int(last or first) + 1))
        for offset in range(len(ports)):
            port = ports[(_next_in_range + offset) % len(ports)]
            if _is_free(port):
                _next_in_range = (_next_in_range + offset + 1) % len(ports)
                return port
        raise RuntimeError(f"no free port in LANG2LTL2_TEST_ZENOH_PORTS={span}")
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def endpoint(port: int) -> str:
    """Return the zenoh endpoint of a loopback TCP port."""
    return f"tcp/127.0.0.1:{port}"


def wait_for(predicate: Callable[[], object], timeout_s: float = 15.0) -> bool:
    """Poll a condition (a message arrived, a peer connected) until it holds or time is up."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.02)
    return bool(predicate())
