"""Errors of the zenoh core. Each message says what was wrong and what to do."""

from __future__ import annotations

__all__ = [
    "BridgeConfigError",
    "EndpointError",
    "PayloadTooLargeError",
    "ServerUnavailableError",
    "ZenohBridgeError",
]


class ZenohBridgeError(Exception):
    """Base class of every error raised by lang2ltl2_zenoh."""


class EndpointError(ZenohBridgeError, ValueError):
    """A zenoh endpoint is malformed or leaves loopback without being allowed to."""


class BridgeConfigError(ZenohBridgeError, ValueError):
    """The bridge's parameters contradict each other or name something not on an allow-list."""


class PayloadTooLargeError(ZenohBridgeError):
    """A payload is over the configured size limit (names its size and the limit)."""


class ServerUnavailableError(ZenohBridgeError):
    """No grounding server answered over zenoh (gone, not started, or too slow)."""
