"""The spg node: errors before the map, relation checks after the latched map arrives."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import pytest
import rclpy
from geometry_msgs.msg import Point
from lang2ltl2_grounding.nodes.spg_node import SpgNode
from lang2ltl2_msgs.msg import CandidateList, LandmarkCandidate
from lang2ltl2_msgs.msg import SemanticMap as SemanticMapMsg
from lang2ltl2_msgs.msg import SpatialPredicate as SpatialPredicateMsg
from lang2ltl2_msgs.srv import GroundSpatialPredicate
from lang2ltl2_ros.qos import MAP_QOS
from lang2ltl2_ros.spinning import spinning
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from semantic_map.conversions import map_to_msg
from semantic_map.core.model import Landmark, SemanticMap, Waypoint


def _map() -> SemanticMap:
    landmarks = {
        "bakery": Landmark("bakery", "Bakery", {"shop": "bakery"}, 0.0, 0.0, "w0"),
        "car_east": Landmark("car_east", "", {}, 10.0, 0.0, "w1"),
        "car_west": Landmark("car_west", "", {}, -10.0, 0.0, "w2"),
    }
    waypoints = {"w0": Waypoint("w0", 0.0, 0.0), "w1": Waypoint("w1", 10.0, 0.0),
                 "w2": Waypoint("w2", -10.0, 0.0)}
    return SemanticMap("cars", waypoints, [], landmarks)


def _request(robot_y: float) -> GroundSpatialPredicate.Request:
    return GroundSpatialPredicate.Request(
        predicate=SpatialPredicateMsg(
            symbol="a", expression="the car to the right of the bakery", relation="right of",
            figure="car", grounds=["bakery"]),
        figure_candidates=CandidateList(expression="car", candidates=[
            LandmarkCandidate(landmark_id="car_west", score=0.9),
            LandmarkCandidate(landmark_id="car_east", score=0.8)]),
        ground_candidates=[CandidateList(expression="bakery", candidates=[
            LandmarkCandidate(landmark_id="bakery", score=0.7)])],
        robot_position=Point(x=0.0, y=robot_y, z=0.0))


def test_spg_node_grounds_after_the_map_arrives(
        context: rclpy.context.Context, call_service: Callable[..., Any]) -> None:
    # REG's candidates only: this test checks the relation geometry on the given candidates
    # (spatial search would find car_west for the "bad" request; test_spg_spatial_node.py).
    node = SpgNode(context=context, parameter_overrides=[
        Parameter("max_distance_m", value=30.0), Parameter("spatial_search", value=False)])
    helper = rclpy.create_node("spg_test_helper", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(helper)
    try:
        with spinning(executor):
            client = helper.create_client(GroundSpatialPredicate, "/spg/ground")
            assert client.wait_for_service(timeout_sec=10.0)
            answer = call_service(client, _request(-20.0))
            assert not answer.success and "no map received yet" in answer.error

            publisher = helper.create_publisher(SemanticMapMsg, "/semantic_map", MAP_QOS)
            publisher.publish(map_to_msg(_map(), include_images=False))
            deadline = time.monotonic() + 20.0
            while node.grounder is None and time.monotonic() < deadline:
                time.sleep(0.05)
            assert node.grounder is not None, "the spg node did not receive the latched map"
            assert node.grounder.max_distance_m == 30.0

            # robot south, looking north: right is east
            answer = call_service(client, _request(-20.0))
            assert answer.success, answer.error
            assert answer.grounding.landmark_id == "car_east"
            assert answer.grounding.score == pytest.approx(0.8 * 0.7)

            # robot north, looking south: right is west
            answer = call_service(client, _request(20.0))
            assert answer.success and answer.grounding.landmark_id == "car_west"

            bad = _request(20.0)
            bad.figure_candidates.candidates = [
                LandmarkCandidate(landmark_id="car_east", score=0.9)]
            answer = call_service(client, bad)
            assert not answer.success and "right of" in answer.error and "'car'" in answer.error

            answer = call_service(client, _request(20.0))  # the node still answers
            assert answer.success
    finally:
        helper.destroy_node()
        node.destroy_node()


def test_conversions_round_trip() -> None:
    from lang2ltl2_grounding.conversions import (
        candidate_list_to_msg,
        candidates_from_msg,
        grounding_from_msg,
        grounding_to_msg,
        predicate_from_msg,
        predicate_to_msg,
        predicates_from_msg,
        predicates_to_msg,
    )
    from lang2ltl2_grounding.core.types import Candidate, SpatialPredicate, SymbolGrounding

    predicate = SpatialPredicate("b", "the bench between the cafe and the bank", "between",
                                 "bench", ("cafe", "bank"))
    assert predicate_from_msg(predicate_to_msg(predicate)) == predicate
    assert predicates_from_msg(predicates_to_msg([predicate, predicate])) == [predicate] * 2
    candidates = [Candidate("cafe", 0.75), Candidate("bank", 0.5)]
    message = candidate_list_to_msg("the cafe", candidates)
    assert message.expression == "the cafe" and candidates_from_msg(message) == candidates
    grounding = SymbolGrounding("b", predicate.expression, "bench_1", 0.25, tuple(candidates))
    assert grounding_from_msg(grounding_to_msg(grounding)) == grounding
