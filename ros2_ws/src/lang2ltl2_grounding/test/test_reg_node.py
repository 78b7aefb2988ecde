"""The reg node: errors before the map, ranking after the latched map arrives."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from lang2ltl2_grounding.nodes.reg_node import RegNode
from lang2ltl2_msgs.msg import SemanticMap as SemanticMapMsg
from lang2ltl2_msgs.srv import GroundReferringExpressions
from lang2ltl2_ros.qos import MAP_QOS
from lang2ltl2_ros.spinning import spinning
from rclpy.executors import SingleThreadedExecutor
from semantic_map.conversions import map_to_msg
from semantic_map.core.model import Landmark, SemanticMap, Waypoint


def _small_map() -> SemanticMap:
    landmarks = {
        "jiaho_supermarket": Landmark("jiaho_supermarket", "Jiaho supermarket",
                                      {"shop": "supermarket"}, 0.0, 5.0, "w0"),
        "panera_bread": Landmark("panera_bread", "Panera Bread",
                                 {"amenity": "fast_food", "cuisine": "sandwich"}, 20.0, 5.0, "w1"),
        "citibank": Landmark("citibank", "Citibank", {"amenity": "bank"}, 40.0, 5.0, "w2"),
    }
    waypoints = {f"w{i}": Waypoint(f"w{i}", 20.0 * i, 0.0) for i in range(3)}
    return SemanticMap("small", waypoints, [], landmarks)


def test_reg_node_ranks_after_the_map_arrives(
        context: rclpy.context.Context, call_service: Callable[..., Any]) -> None:
    node = RegNode(context=context)
    helper = rclpy.create_node("reg_test_helper", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(helper)
    try:
        with spinning(executor):
            client = helper.create_client(GroundReferringExpressions, "/reg/ground")
            assert client.wait_for_service(timeout_sec=10.0)
            request = GroundReferringExpressions.Request(expressions=["the supermarket"], top_k=2)
            answer = call_service(client, request, timeout=30.0)
            assert not answer.success and "no map received yet" in answer.error

            publisher = helper.create_publisher(SemanticMapMsg, "/semantic_map", MAP_QOS)
            publisher.publish(map_to_msg(_small_map(), include_images=False))
            deadline = time.monotonic() + 30.0
            while node.ranker is None and time.monotonic() < deadline:
                time.sleep(0.05)
            assert node.ranker is not None, "the reg node did not receive the latched map"

            request = GroundReferringExpressions.Request(
                expressions=["the supermarket", "Panera Bread"], top_k=2)
            answer = call_service(client, request, timeout=30.0)
            assert answer.success, answer.error
            assert [r.expression for r in answer.results] == ["the supermarket", "Panera Bread"]
            assert answer.results[0].candidates[0].landmark_id == "jiaho_supermarket"
            assert answer.results[1].candidates[0].landmark_id == "panera_bread"
            assert len(answer.results[0].candidates) == 2

            answer = call_service(
                client, GroundReferringExpressions.Request(expressions=["the moon"]), timeout=30.0)
            assert not answer.success and "matches 'the moon'" in answer.error

            answer = call_service(
                client, GroundReferringExpressions.Request(expressions=["the bank"]), timeout=30.0)
            assert answer.success and answer.results[0].candidates[0].landmark_id == "citibank"
            assert len(answer.results[0].candidates) == 3  # top_k 0: the default 10, 3 landmarks
    finally:
        helper.destroy_node()
        node.destroy_node()
