"""The ``spg`` node: spatial predicate grounding as the service ``/spg/ground``.

Subscribes the latched ``/semantic_map`` for landmark positions. ``/spg/ground`` takes a
predicate, the REG candidates of its figure and grounds, and the robot position, and answers
the chosen landmark (:func:`~lang2ltl2_grounding.core.spg.ground_predicate`). Before the first
map, and when no candidate satisfies the relation, it answers ``success: false`` with the
reason.

Parameters: ``max_distance_m`` (figure-to-ground limit: 50 m outdoors, 2 m indoors),
``relation_backend`` ("embedded" or "remote": the embedder mapping unknown relation phrases to
known ones), ``remote_base_url``, ``remote_model``, ``remote_api_key_env``,
``remote_timeout_s``, ``remote_max_retries``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import rclpy
from lang2ltl2_msgs.msg import SemanticMap as SemanticMapMsg
from lang2ltl2_msgs.srv import GroundSpatialPredicate
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from semantic_map.conversions import map_from_msg
from semantic_map.qos import MAP_QOS

from lang2ltl2_grounding.conversions import (
    candidates_from_msg,
    grounding_to_msg,
    predicate_from_msg,
)
from lang2ltl2_grounding.core.embeddings import make_embedder
from lang2ltl2_grounding.core.errors import GroundingError
from lang2ltl2_grounding.core.relations import DEFAULT_MAX_DISTANCE_M
from lang2ltl2_grounding.core.spg import SpatialPredicateGrounder

__all__ = ["MAP_TOPIC", "SpgConfig", "SpgNode", "main"]

#: The latched map topic of the map server.
MAP_TOPIC = "/semantic_map"


@dataclass(frozen=True)
class SpgConfig:
    """Parameters of the spg node, read once at start."""

    max_distance_m: float
    relation_backend: str
    remote_base_url: str
    remote_model: str
    remote_api_key_env: str
    remote_timeout_s: float
    remote_max_retries: int


class SpgNode(Node):
    """Serves ``/spg/ground`` (lang2ltl2_msgs/srv/GroundSpatialPredicate) over the map."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__("spg", **node_options)
        self.config = self._declare_parameters()
        if self.config.max_distance_m <= 0:
            raise ValueError(f"max_distance_m must be positive, got {self.config.max_distance_m}")
        # The embedding model loads only when an unknown relation phrase first needs it.
        self.embedder = make_embedder(
            self.config.relation_backend,
            base_url=self.config.remote_base_url,
            model=self.config.remote_model,
            api_key_env=self.config.remote_api_key_env,
            timeout_s=self.config.remote_timeout_s,
            max_retries=self.config.remote_max_retries,
        )
        self.grounder: SpatialPredicateGrounder | None = None
        self.map_error = ""
        self.create_subscription(SemanticMapMsg, MAP_TOPIC, self._on_map, MAP_QOS)
        self.create_service(GroundSpatialPredicate, "~/ground", self._on_ground)
        self.get_logger().info(f"spg ready: /spg/ground, waiting for {MAP_TOPIC}")

    def _declare_parameters(self) -> SpgConfig:
        def declare(name: str, default: Any, description: str) -> Any:
            return self.declare_parameter(
                name, default, ParameterDescriptor(description=description)).value

        return SpgConfig(
            max_distance_m=float(declare(
                "max_distance_m", DEFAULT_MAX_DISTANCE_M,
                "largest figure-to-ground distance in metres (50 outdoors, 2 indoors)")),
            relation_backend=declare(
                "relation_backend", "embedded",
                "embedder for unknown relation phrases: 'embedded' or 'remote'"),
            remote_base_url=declare("remote_base_url", "", "OpenAI-compatible API root (/v1)"),
            remote_model=declare("remote_model", "", "remote embedding model name"),
            remote_api_key_env=declare(
                "remote_api_key_env", "OPENAI_API_KEY", "environment variable with the key"),
            remote_timeout_s=float(declare("remote_timeout_s", 30.0, "remote request timeout")),
            remote_max_retries=int(declare("remote_max_retries", 3, "remote retries, backoff")),
        )

    def _on_map(self, message: SemanticMapMsg) -> None:
        try:
            semantic_map = map_from_msg(message)
            self.grounder = SpatialPredicateGrounder(
                semantic_map.landmarks, self.embedder, self.config.max_distance_m)
            self.map_error = ""
        except Exception as error:  # noqa: BLE001 - a bad map must not stop the node
            self.grounder = None
            self.map_error = f"the map {message.name!r} could not be used ({error})"
            self.get_logger().error(self.map_error)
            return
        self.get_logger().info(
            f"map {semantic_map.name!r}: {len(semantic_map.landmarks)} landmarks")

    def _on_ground(
        self,
        request: GroundSpatialPredicate.Request,
        response: GroundSpatialPredicate.Response,
    ) -> GroundSpatialPredicate.Response:
        response.success = False
        if self.grounder is None:
            response.error = self.map_error or (
                f"no map received yet on {MAP_TOPIC}; start the map server (make up) and retry")
            return response
        try:
            grounding = self.grounder(
                predicate_from_msg(request.predicate),
                candidates_from_msg(request.figure_candidates),
                [candidates_from_msg(c) for c in request.ground_candidates],
                (float(request.robot_position.x), float(request.robot_position.y)),
            )
        except GroundingError as error:
            response.error = str(error)
            return response
        except Exception as error:  # noqa: BLE001 - a node never dies on one request
            self.get_logger().error(f"spg failed: {error!r}")
            response.error = f"internal error in spg ({type(error).__name__}: {error})"
            return response
        response.success = True
        response.error = ""
        response.grounding = grounding_to_msg(grounding)
        return response


def main(args: list[str] | None = None) -> None:
    """Run the spg node until Ctrl-C or shutdown."""
    rclpy.init(args=args)
    node = SpgNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
