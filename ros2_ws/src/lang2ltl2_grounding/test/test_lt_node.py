"""The lt node: /lt/translate answers, bad input gets success=false, the node keeps going."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import rclpy
from lang2ltl2_grounding.nodes.lt_node import LtNode
from lang2ltl2_ltl.spot_adapter import are_equivalent
from lang2ltl2_msgs.srv import TranslateLifted
from lang2ltl2_ros.spinning import spinning
from rclpy.executors import SingleThreadedExecutor


def test_lt_node_serves_translate(
        context: rclpy.context.Context, call_service: Callable[..., Any]) -> None:
    node = LtNode(context=context)
    client_node = rclpy.create_node("lt_test_client", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(client_node)
    try:
        with spinning(executor):
            client = client_node.create_client(TranslateLifted, "/lt/translate")
            assert client.wait_for_service(timeout_sec=10.0)
            answer = call_service(client, TranslateLifted.Request(
                lifted_command="go to a and then b, and always avoid c"))
            assert answer.success, answer.error
            assert are_equivalent(answer.lifted_ltl, "F(a & F b) & G !c")
            assert 0.5 <= answer.confidence <= 1.0

            answer = call_service(client, TranslateLifted.Request(lifted_command=""))
            assert not answer.success and "empty" in answer.error

            answer = call_service(client, TranslateLifted.Request(lifted_command="x" * 50_000))
            assert not answer.success and "no lifted symbol" in answer.error

            answer = call_service(
                client, TranslateLifted.Request(lifted_command=" ".join(["a"] * 500)))
            assert not answer.success and "words" in answer.error

            answer = call_service(client, TranslateLifted.Request(lifted_command="always avoid b"))
            assert answer.success and are_equivalent(answer.lifted_ltl, "G !b")
    finally:
        client_node.destroy_node()
        node.destroy_node()


def test_lt_node_beam_size_parameter(context: rclpy.context.Context) -> None:
    from rclpy.parameter import Parameter

    node = LtNode(context=context,
                  parameter_overrides=[Parameter("beam_size", Parameter.Type.INTEGER, 3)])
    try:
        assert node.translator.beam_size == 3
        assert are_equivalent(node.translator.translate("visit a").lifted_ltl, "F a")
    finally:
        node.destroy_node()
