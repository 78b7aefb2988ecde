"""The ``spg`` node: spatial predicate grounding as the service ``~/ground`` (``<ns>/spg/ground``).

Subscribes the latched ``semantic_map`` for landmark positions. ``~/ground`` takes a
predicate, the REG candidates of its figure and grounds, and the robot position, and answers
the chosen landmark (:func:`~lang2ltl2_grounding.core.spg.ground_predicate`). Before the first
map, and when no candidate satisfies the relation, it answers ``success: false`` with the
reason.

Spatial search (``spatial_search``, default true): for each map the node also builds a
:class:`~lang2ltl2_grounding.core.reg.LandmarkRanker` with the reg node's embedder backend,
``text_mode`` and embedding cache (``cache_dir``), so the landmark vectors are a cache hit, not
a re-embedding, and SPG takes the landmarks near the ground candidates as figure candidates
too (the same core code as ``lang2ltl2 ground``; :mod:`lang2ltl2_grounding.core.spg`).

Parameters (``SpgConfig``; the package README's table): ``max_distance_m`` (figure-to-ground
limit: 50 m outdoors, 2 m indoors), ``spatial_search``, ``min_similarity``, ``text_mode``,
``cache_dir`` (as on the reg node), ``backend`` ("embedded" or "remote": the embedder of
relation phrases and figure phrases) and the shared remote backend parameters.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import rclpy
from lang2ltl2_msgs.msg import SemanticMap as SemanticMapMsg
from lang2ltl2_msgs.srv import GroundSpatialPredicate
from lang2ltl2_ros.parameters import declare_config, describe
from lang2ltl2_ros.qos import MAP_QOS
from lang2ltl2_ros.spinning import spin_until_shutdown
from rclpy.node import Node
from semantic_map.conversions import map_from_msg

from lang2ltl2_grounding.conversions import (
    candidates_from_msg,
    grounding_to_msg,
    predicate_from_msg,
)
from lang2ltl2_grounding.core.embeddings import (
    make_embedder,
)
from lang2ltl2_grounding.core.errors import GroundingError
from lang2ltl2_grounding.core.reg import LandmarkRanker
from lang2ltl2_grounding.core.relations import DEFAULT_MAX_DISTANCE_M
from lang2ltl2_grounding.core.spg import SpatialPredicateGrounder
from lang2ltl2_grounding.names import MAP_TOPIC, SPG_SERVE
from lang2ltl2_grounding.parameters import RankerParameters

__all__ = ["SpgConfig", "SpgNode", "main"]


@dataclass(frozen=True)
class SpgConfig(RankerParameters):
    """Parameters of the spg node, read once at start.

    Its backend embeds relation phrases (an unknown phrase maps to the most similar known
    relation) and, with spatial search, figure phrases; the model loads on first need. Set
    ``min_similarity``, ``text_mode`` and ``cache_dir`` as on the reg node.
    """

    max_distance_m: float = field(default=DEFAULT_MAX_DISTANCE_M, metadata=describe(
        "figure-to-ground distance limit in metres (paper: 50 outdoors, 2 indoors)"))
    spatial_search: bool = field(default=True, metadata=describe(
        "also take the landmarks within max_distance_m of a ground candidate as figure "
        "candidates, scored by the figure phrase (false: REG's top k only)"))


class SpgNode(Node):
    """Serves ``~/ground`` (lang2ltl2_msgs/srv/GroundSpatialPredicate) over the map."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__("spg", **node_options)
        self.config = declare_config(self, SpgConfig)
        if self.config.max_distance_m <= 0:
            raise ValueError(f"max_distance_m must be positive, got {self.config.max_distance_m}")
        # The embedding model loads only when an unknown relation phrase first needs it.
        self.embedder = make_embedder(self.config.backend, **self.config.remote_options())
        self.cache = self.config.embedding_cache(warn=self.get_logger().warning)
        self.ranker: LandmarkRanker | None = None
        self.grounder: SpatialPredicateGrounder | None = None
        self.map_error = ""
        self._map_subscription = self.create_subscription(
            SemanticMapMsg, MAP_TOPIC, self._on_map, MAP_QOS)
        self.create_service(GroundSpatialPredicate, SPG_SERVE, self._on_ground)
        served = self.resolve_service_name(SPG_SERVE)
        self.get_logger().info(
            f"spg ready: {served}, waiting for {self._map_subscription.topic_name}")

    def _on_map(self, message: SemanticMapMsg) -> None:
        try:
            semantic_map = map_from_msg(message)
            self.ranker = None
            if self.config.spatial_search:
                self.ranker = self.config.landmark_ranker(
                    semantic_map, self.embedder, self.cache)
            self.grounder = SpatialPredicateGrounder(
                semantic_map.landmarks, self.embedder, self.config.max_distance_m,
                scorer=self.ranker)
            self.map_error = ""
        except Exception as error:  # noqa: BLE001 - a bad map must not stop the node
            self.ranker = None
            self.grounder = None
            self.map_error = f"the map {message.name!r} could not be used ({error})"
            self.get_logger().error(self.map_error)
            return
        source = ""
        if self.ranker is not None:
            source = {True: ", landmark vectors from the embedding cache",
                      False: ", landmarks embedded (cached for next time)"}.get(
                self.ranker.cache_hit, ", landmarks embedded")
        self.get_logger().info(
            f"map {semantic_map.name!r}: {len(semantic_map.landmarks)} landmarks{source}")
        try:  # embed the relation phrasings now: the first unknown phrase pays nothing
            self.grounder.resolver.prepare()
        except Exception as error:  # noqa: BLE001 - e.g. a remote embedder that is down
            self.get_logger().warning(
                f"the relation phrasings could not be embedded ahead of the first command "
                f"({error}); they are embedded when a command needs them")

    def _on_ground(
        self,
        request: GroundSpatialPredicate.Request,
        response: GroundSpatialPredicate.Response,
    ) -> GroundSpatialPredicate.Response:
        response.success = False
        if self.grounder is None:
            response.error = self.map_error or (
                f"no map received yet on {self._map_subscription.topic_name}; start the map "
                "server (make up) and retry")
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
    spin_until_shutdown(SpgNode())


if __name__ == "__main__":
    main()
