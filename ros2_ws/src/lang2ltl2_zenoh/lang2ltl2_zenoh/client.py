"""The ROS-free ground_command client: ``lang2ltl2 ground --zenoh ENDPOINT "command" --json``.

Opens a zenoh session in client mode on the given endpoint (no scouting), sends the command
to ``lang2ltl2/<namespace>/ground_command`` and decodes the CDR answer with rosbags. The JSON
printed has the keys and values of the local ``lang2ltl2 ground --json`` (the grounding
package's ``GroundingResult``); ``timings_ms`` is empty, since the service answer does not
carry the server's step timings.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

from lang2ltl2_zenoh.core import cdr
from lang2ltl2_zenoh.core.errors import ZenohBridgeError
from lang2ltl2_zenoh.core.keys import key_expression
from lang2ltl2_zenoh.core.query import (
    DEFAULT_MAX_PAYLOAD_BYTES,
    GROUND_REQUEST_TYPE,
    GROUND_RESPONSE_TYPE,
    ground_command_query,
)
from lang2ltl2_zenoh.core.session import SessionSettings, open_session
from lang2ltl2_zenoh.names import GROUND_COMMAND_SERVICE

__all__ = ["GroundingClient", "response_json", "run_ground", "wait_until_served"]


class GroundingClient:
    """A zenoh client of a graph's ``ground_command`` queryable (use as a context manager)."""

    def __init__(self, connect: Sequence[str], namespace: str = "", timeout_s: float = 60.0,
                 max_payload_bytes: int = DEFAULT_MAX_PAYLOAD_BYTES, config_file: str = "",
                 allow_non_loopback: bool = False) -> None:
        import zenoh

        self.key = key_expression(namespace, GROUND_COMMAND_SERVICE)
        self.timeout_s = timeout_s
        self.max_payload_bytes = max_payload_bytes
        settings = SessionSettings(mode="client", connect=tuple(connect),
                                   config_file=config_file,
                                   allow_non_loopback=allow_non_loopback, exit_on_failure=True)
        if not settings.connect:
            raise ZenohBridgeError("give a zenoh endpoint to connect to, e.g. tcp/127.0.0.1:7447")
        try:
            self.session = open_session(settings)
        except zenoh.ZError as error:
            raise ZenohBridgeError(
                f"cannot reach a zenoh peer at {', '.join(connect)} ({error}); start the graph "
                f"with its bridge, e.g. 'make up ZENOH_LISTEN={connect[0]}'") from None

    def ground(self, command: str) -> Any:
        """Return the decoded GroundCommand response (a rosbags message) to ``command``."""
        request = cdr.encode(cdr.new(GROUND_REQUEST_TYPE, command=command), GROUND_REQUEST_TYPE)
        payload = ground_command_query(self.session, self.key, request, self.timeout_s,
                                       self.max_payload_bytes)
        return cdr.decode(payload, GROUND_RESPONSE_TYPE)

    def close(self) -> None:
        """Close the zenoh session."""
        self.session.close()

    def __enter__(self) -> GroundingClient:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


def response_json(response: Any) -> dict[str, Any]:
    """Return the local ``lang2ltl2 ground --json`` object of a decoded GroundCommand answer."""
    result = response.result
    if not response.success:
        return {"success": False, "error": response.error, "command": result.command}
    return {
        "success": True, "error": "",
        "command": result.command, "lifted_command": result.lifted_command,
        "lifted_ltl": result.lifted_ltl, "ltl": result.ltl,
        "predicates": [
            {"symbol": p.symbol, "expression": p.expression, "relation": p.relation,
             "figure": p.figure, "grounds": list(p.grounds)}
            for p in result.spatial_predicates],
        "groundings": [
            {"symbol": g.symbol, "expression": g.expression, "landmark_id": g.landmark_id,
             "score": g.score,
             "candidates": [{"landmark_id": c.landmark_id, "score": c.score}
                            for c in g.candidates],
             "alternatives": [{"landmark_id": c.landmark_id, "score": c.score}
                              for c in g.alternatives]}
            for g in result.groundings],
        "map_name": result.map_name,
        "timings_ms": {},
        "confidence": result.confidence,
        "weakest_part": result.weakest_part,
    }


def run_ground(args: argparse.Namespace) -> int:
    """Run ``lang2ltl2 ground --zenoh ENDPOINT COMMAND`` (exit 0 grounded, 1 refused, 2 no link).

    ``args`` has ``zenoh`` (comma-separated endpoints), ``zenoh_namespace``, ``command`` and
    ``json``; ``--map`` and ``--start`` belong to the local pipeline and are refused here.
    """
    if args.map is not None or args.start is not None:
        print("lang2ltl2 ground: --map and --start choose the local pipeline's map and robot "
              "position; with --zenoh the server's graph uses its own, so leave them out",
              file=sys.stderr)
        return 2
    try:
        with GroundingClient(args.zenoh.split(","), namespace=args.zenoh_namespace) as client:
            response = client.ground(args.command)
    except (ZenohBridgeError, ValueError) as error:
        print(f"lang2ltl2 ground: {error}", file=sys.stderr)
        return 2
    answer = response_json(response)
    if args.json:
        print(json.dumps(answer))
    elif answer["success"]:
        print(f"command:        {answer['command']}")
        print(f"lifted command: {answer['lifted_command']}")
        print(f"lifted LTL:     {answer['lifted_ltl']}")
        print(f"grounded LTL:   {answer['ltl']}")
        for grounding in answer["groundings"]:
            print(f"  {grounding['symbol']} = {grounding['expression']!r} -> "
                  f"{grounding['landmark_id']} (score {grounding['score']:.3f})")
    else:
        print(f"lang2ltl2 ground: {answer['error']}", file=sys.stderr)
    return 0 if answer["success"] else 1


def wait_until_served(connect: Sequence[str], namespace: str = "",
                      timeout_s: float = 60.0) -> float:
    """Block until ``lang2ltl2/<namespace>/ground_command`` answers over zenoh; return seconds.

    The launcher's readiness handshake for a graph started with a bridge: an empty command is
    answered (with a refusal) once the bridge and the graph's ground_command both run. Raises
    ZenohBridgeError when that does not happen within ``timeout_s``.
    """
    import time

    started = time.monotonic()
    last_error = ""
    while time.monotonic() - started < timeout_s:
        try:
            with GroundingClient(connect, namespace=namespace, timeout_s=5.0) as client:
                client.ground("")
                return time.monotonic() - started
        except ZenohBridgeError as error:
            last_error = str(error)
        time.sleep(0.2)
    raise ZenohBridgeError(f"the zenoh bridge did not answer within {timeout_s:.0f} s: "
                           f"{last_error}")
