"""What a bridge declares, worked out (and checked) from its parameters before it starts.

A bridge plays up to three parts, each named by its parameters:

- **exports** (ROS -> zenoh): each ``export_topics`` topic of the local graph is put on
  ``lang2ltl2/<namespace>/<topic>`` as CDR;
- **imports** (zenoh -> ROS): each ``import_topics`` key is published on the local topic;
- **grounding**: ``serve_ground_command`` answers the queryable
  ``lang2ltl2/<namespace>/ground_command`` with the local graph's ``ground_command`` service (a
  graph with the grounding nodes), or ``ground_over_zenoh`` grounds the local ``nl_command``
  stream and a local ``ground_command`` service through another graph's queryable
  (``lang2ltl2/<grounding_namespace>/ground_command``: a robot without the grounding nodes).

A topic crosses in one direction only, so nothing echoes back and forth.
"""

from __future__ import annotations

from dataclasses import dataclass

from lang2ltl2_zenoh.core.errors import BridgeConfigError
from lang2ltl2_zenoh.core.keys import check_topics, key_expression, liveliness_key
from lang2ltl2_zenoh.core.session import SessionSettings, parse_endpoints
from lang2ltl2_zenoh.names import GROUND_COMMAND_SERVICE, GROUNDED_LTL_TOPIC, NL_COMMAND_TOPIC

__all__ = ["BridgeLayout", "bridge_layout"]


@dataclass(frozen=True)
class BridgeLayout:
    """The checked plan of one bridge: session settings and every key it declares."""

    settings: SessionSettings
    namespace: str
    exports: dict[str, str]
    imports: dict[str, str]
    served_key: str | None
    remote_grounding_key: str | None
    liveliness_key: str
    remote_liveliness_key: str | None
    max_payload_bytes: int


def bridge_layout(*, mode: str, listen: str, connect: str, namespace: str, export_topics: str,
                  import_topics: str, serve_ground_command: bool, ground_over_zenoh: bool,
                  grounding_namespace: str, max_payload_bytes: int, allow_non_loopback: bool,
                  zenoh_config_file: str) -> BridgeLayout:
    """Return the bridge's layout; raise BridgeConfigError or EndpointError saying what to fix.

    ``namespace`` is the key namespace (the node's ROS namespace unless configured).
    """
    settings = SessionSettings(
        mode=mode, listen=tuple(parse_endpoints(listen, allow_non_loopback)),
        connect=tuple(parse_endpoints(connect, allow_non_loopback)),
        config_file=zenoh_config_file, allow_non_loopback=allow_non_loopback)
    if not settings.listen and not settings.connect and not zenoh_config_file:
        raise BridgeConfigError(
            "the bridge has no zenoh endpoint; set listen (e.g. tcp/127.0.0.1:7447) on the "
            "graph others reach, connect on the ones that reach it, or zenoh_config_file")
    if max_payload_bytes < 1024:
        raise BridgeConfigError(
            f"max_payload_bytes is {max_payload_bytes}; give at least 1024 bytes")
    exports = check_topics(export_topics, "export_topics")
    imports = check_topics(import_topics, "import_topics")
    both = sorted(set(exports) & set(imports))
    if both:
        raise BridgeConfigError(
            f"{', '.join(both)} is in both export_topics and import_topics; a topic crosses in "
            "one direction only (it would echo back and forth)")
    if serve_ground_command and ground_over_zenoh:
        raise BridgeConfigError(
            "serve_ground_command and ground_over_zenoh are both true; a graph either has the "
            "grounding nodes (serve them) or uses another graph's (ground over zenoh)")
    if ground_over_zenoh and GROUNDED_LTL_TOPIC in imports:
        raise BridgeConfigError(
            "ground_over_zenoh publishes grounded_ltl itself; take it out of import_topics")
    if ground_over_zenoh and NL_COMMAND_TOPIC in exports:
        raise BridgeConfigError(
            "ground_over_zenoh grounds nl_command here; take it out of export_topics")
    return BridgeLayout(
        settings=settings,
        namespace=namespace,
        exports={topic: key_expression(namespace, topic) for topic in exports},
        imports={topic: key_expression(namespace, topic) for topic in imports},
        served_key=(key_expression(namespace, GROUND_COMMAND_SERVICE)
                    if serve_ground_command else None),
        remote_grounding_key=(key_expression(grounding_namespace, GROUND_COMMAND_SERVICE)
                              if ground_over_zenoh else None),
        liveliness_key=liveliness_key(namespace),
        remote_liveliness_key=liveliness_key(grounding_namespace) if ground_over_zenoh else None,
        max_payload_bytes=max_payload_bytes,
    )
