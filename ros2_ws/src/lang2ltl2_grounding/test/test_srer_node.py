"""The srer node: /srer/recognize answers, bad input gets success=false, the node keeps going."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import rclpy
from lang2ltl2_grounding.nodes.srer_node import SrerNode
from lang2ltl2_msgs.srv import RecognizeSpatialReferences
from lang2ltl2_ros.spinning import spinning
from rclpy.executors import SingleThreadedExecutor


def test_srer_node_serves_recognize(
        context: rclpy.context.Context, call_service: Callable[..., Any]) -> None:
    node = SrerNode(context=context)
    client_node = rclpy.create_node("srer_test_client", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(client_node)
    try:
        with spinning(executor):
            client = client_node.create_client(RecognizeSpatialReferences, "/srer/recognize")
            assert client.wait_for_service(timeout_sec=10.0)
            request = RecognizeSpatialReferences.Request()

            request.command = ("go to Panera Bread and then the supermarket, and always avoid "
                               "Happy Lamb Hot Pot")
            answer = call_service(client, request)
            assert answer.success, answer.error
            assert answer.lifted_command == "go to a and then b, and always avoid c"
            assert [(p.symbol, p.figure) for p in answer.predicates] == [
                ("a", "Panera Bread"), ("b", "the supermarket"), ("c", "Happy Lamb Hot Pot")]

            request.command = ""
            answer = call_service(client, request)
            assert not answer.success and "the command is empty" in answer.error

            request.command = "x" * 50_000
            answer = call_service(client, request)
            assert not answer.success and "limit of 2000" in answer.error

            request.command = "visit the red car to the right of the bakery"
            answer = call_service(client, request)
            assert answer.success, answer.error
            predicate = answer.predicates[0]
            assert (predicate.relation, predicate.figure, list(predicate.grounds)) == (
                "right of", "red car", ["bakery"])
    finally:
        client_node.destroy_node()
        node.destroy_node()
