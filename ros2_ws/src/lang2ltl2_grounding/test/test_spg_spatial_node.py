"""The spg node's spatial search: the same answer as the in-process pipeline, from the cache."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import rclpy
from geometry_msgs.msg import Point
from lang2ltl2_grounding.conversions import candidate_list_to_msg, predicate_to_msg
from lang2ltl2_grounding.core.embeddings import EmbeddingCache
from lang2ltl2_grounding.core.pipeline import GroundingPipeline
from lang2ltl2_grounding.core.reg import LandmarkRanker
from lang2ltl2_grounding.core.relations import RELATION_PHRASES
from lang2ltl2_grounding.core.spg import SpatialPredicateGrounder
from lang2ltl2_grounding.core.types import LiftedCommand, SpatialPredicate, Translation
from lang2ltl2_grounding.nodes import spg_node
from lang2ltl2_msgs.msg import SemanticMap as SemanticMapMsg
from lang2ltl2_msgs.srv import GroundSpatialPredicate
from lang2ltl2_ros.qos import MAP_QOS
from lang2ltl2_ros.spinning import spinning
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from semantic_map.conversions import map_to_msg
from spg_city_support import TARGET_HOTEL, WordEmbedder, helsinki_like_map

ROBOT = (400.0, 400.0)
PREDICATE = SpatialPredicate("a", "the hotel east of Brasserie Le Havre", "east of", "the hotel",
                             ("Brasserie Le Havre",))


class _Recognizer:
    def recognize(self, command: str) -> LiftedCommand:
        return LiftedCommand(command, "go to a", (PREDICATE,))


class _Translator:
    def translate(self, lifted_command: str) -> Translation:
        return Translation("F a")


def test_node_and_in_process_paths_agree(
        context: rclpy.context.Context, call_service: Callable[..., Any], tmp_path: Path,
        monkeypatch: pytest.MonkeyPatch) -> None:
    city = helsinki_like_map()
    # In process (build_pipeline's wiring): one ranker for REG and SPG's spatial search; it
    # embeds the landmarks and writes the cache entry the node then reads.
    ranker = LandmarkRanker(city.landmarks, WordEmbedder(), map_name=city.name,
                            cache=EmbeddingCache(tmp_path))
    assert ranker.cache_hit is False
    pipeline = GroundingPipeline(
        _Recognizer(), _Translator(), ranker,
        SpatialPredicateGrounder(city.landmarks, WordEmbedder(), 50.0, scorer=ranker),
        map_name=city.name)
    in_process = pipeline.ground("go to the hotel east of Brasserie Le Havre", ROBOT)
    assert in_process.ltl == f"F{TARGET_HOTEL}"
    expected = in_process.groundings[0]

    node_embedder = WordEmbedder()
    monkeypatch.setattr(spg_node, "make_embedder", lambda *args, **kwargs: node_embedder)
    node = spg_node.SpgNode(context=context, parameter_overrides=[
        Parameter("cache_dir", value=str(tmp_path))])
    helper = rclpy.create_node("spg_spatial_test_helper", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(helper)
    try:
        with spinning(executor):
            client = helper.create_client(GroundSpatialPredicate, "/spg/ground")
            assert client.wait_for_service(timeout_sec=10.0)
            publisher = helper.create_publisher(SemanticMapMsg, "/semantic_map", MAP_QOS)
            publisher.publish(map_to_msg(city, include_images=False))
            deadline = time.monotonic() + 20.0
            while node.grounder is None and time.monotonic() < deadline:
                time.sleep(0.05)
            assert node.grounder is not None, "the spg node did not receive the latched map"
            assert node.ranker is not None and node.ranker.cache_hit is True
            # A cache hit: no landmark embedded again; the only batch the node may embed is
            # the relation phrasings, ahead of the first command (RelationResolver.prepare).
            assert set(node_embedder.calls) <= {len(RELATION_PHRASES)}, node_embedder.calls

            # What the grounding node sends: REG's top 10 of the figure and of the ground.
            request = GroundSpatialPredicate.Request(
                predicate=predicate_to_msg(PREDICATE),
                figure_candidates=candidate_list_to_msg("the hotel", ranker.rank("the hotel", 10)),
                ground_candidates=[candidate_list_to_msg(
                    "Brasserie Le Havre", ranker.rank("Brasserie Le Havre", 10))],
                robot_position=Point(x=ROBOT[0], y=ROBOT[1], z=0.0))
            answer = call_service(client, request)
            assert answer.success, answer.error
            assert answer.grounding.landmark_id == expected.landmark_id == TARGET_HOTEL
            assert answer.grounding.score == pytest.approx(expected.score)
            assert [c.landmark_id for c in answer.grounding.candidates] == [
                c.landmark_id for c in expected.candidates]

            request.predicate.relation = "north of"
            request.ground_candidates = [candidate_list_to_msg(
                "Brasserie Le Havre", ranker.rank("Brasserie Le Havre", 1))]
            answer = call_service(client, request)
            assert not answer.success and "north of" in answer.error
    finally:
        helper.destroy_node()
        node.destroy_node()
