"""The ``ground_command`` round trip over zenoh, the payload limit, and their errors.

Shared by the bridge (a robot whose grounding runs elsewhere) and the ROS-free client: one
zenoh ``get`` on ``lang2ltl2/<namespace>/ground_command`` with a CDR
``GroundCommand_Request``; the answer is the CDR ``GroundCommand_Response``, or a zenoh error
reply holding a sentence.
"""

from __future__ import annotations

import time
from typing import Any

from lang2ltl2_zenoh.core.errors import PayloadTooLargeError, ServerUnavailableError

__all__ = [
    "DEFAULT_MAX_PAYLOAD_BYTES",
    "GROUND_REQUEST_TYPE",
    "GROUND_RESPONSE_TYPE",
    "cdr_encoding",
    "check_payload_size",
    "ground_command_query",
]

#: Largest payload that crosses by default (a GroundedLTL with ten candidates per symbol is a
#: few kilobytes; a plan over a thousand waypoints well under this).
DEFAULT_MAX_PAYLOAD_BYTES = 262_144
GROUND_REQUEST_TYPE = "lang2ltl2_msgs/srv/GroundCommand_Request"
GROUND_RESPONSE_TYPE = "lang2ltl2_msgs/srv/GroundCommand_Response"


def cdr_encoding(type_name: str) -> Any:
    """Return the zenoh encoding ``application/cdr;<type>`` that labels a payload's schema."""
    import zenoh

    return zenoh.Encoding.APPLICATION_CDR.with_schema(type_name)


def check_payload_size(payload: bytes, limit: int, what: str) -> None:
    """Raise PayloadTooLargeError when ``payload`` is longer than ``limit`` bytes."""
    if len(payload) > limit:
        raise PayloadTooLargeError(
            f"{what} is {len(payload)} bytes, over the limit of {limit} bytes "
            "(max_payload_bytes); refused. Raise max_payload_bytes on both ends if such "
            "payloads are expected")


def ground_command_query(session: Any, key: str, request: bytes, timeout_s: float,
                         max_payload_bytes: int) -> bytes:
    """Send one CDR ground_command request on ``key``; return the CDR response bytes.

    Raises PayloadTooLargeError for a request or answer over the limit, and
    ServerUnavailableError when no server is connected, it does not answer within
    ``timeout_s``, or it answers with an error reply (its sentence passed on).
    """
    check_payload_size(request, max_payload_bytes, "the ground_command request")
    started = time.monotonic()
    errors = []
    for reply in session.get(key, payload=request, encoding=cdr_encoding(GROUND_REQUEST_TYPE),
                             timeout=timeout_s):
        if reply.ok is not None:
            payload = reply.ok.payload.to_bytes()
            check_payload_size(payload, max_payload_bytes, f"the answer on {key}")
            return payload
        errors.append(reply.err.payload.to_string())
    timed_out = time.monotonic() - started >= 0.9 * timeout_s
    if errors and not (timed_out and set(errors) == {"Timeout"}):  # zenoh's own timeout reply
        raise ServerUnavailableError(f"the grounding server on {key} refused: {errors[0]}")
    if not timed_out:
        raise ServerUnavailableError(
            f"no grounding server is reachable on zenoh key {key}: none is connected (it is "
            "not running, its bridge has another namespace, or the link is down; a bridge "
            "reconnects by itself when it comes back)")
    raise ServerUnavailableError(
        f"the grounding server on zenoh key {key} did not answer within {timeout_s:.0f} s; "
        "check its graph's logs, or raise the timeout")
