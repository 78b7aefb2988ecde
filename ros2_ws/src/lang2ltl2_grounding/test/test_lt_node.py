"""The lt node: /lt/translate answers, bad input gets success=false, the node keeps going."""

from __future__ import annotations

import os
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

# The network rule: a domain of this run's own, loopback only, set before rclpy is imported.
os.environ["ROS_DOMAIN_ID"] = os.environ.get(
    "LANG2LTL2_TEST_DOMAIN_ID", str(1 + os.getpid() % 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(
    Path(__file__).resolve().parents[4] / "config" / "fastdds_loopback.xml")
DOMAIN_ID = int(os.environ["ROS_DOMAIN_ID"])

import rclpy  # noqa: E402
from apmdp_planner.core.ltl import are_equivalent  # noqa: E402
from lang2ltl2_grounding.nodes.lt_node import LtNode  # noqa: E402
from lang2ltl2_msgs.srv import TranslateLifted  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402


@pytest.fixture()
def context() -> Iterator[rclpy.context.Context]:
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def _call(client, request, timeout: float = 20.0):  # noqa: ANN001, ANN202
    future = client.call_async(request)
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    assert done.wait(timeout), "no answer from /lt/translate"
    return future.result()


def test_lt_node_serves_translate(context: rclpy.context.Context) -> None:
    node = LtNode(context=context)
    client_node = rclpy.create_node("lt_test_client", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(client_node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        client = client_node.create_client(TranslateLifted, "/lt/translate")
        assert client.wait_for_service(timeout_sec=10.0)
        answer = _call(client, TranslateLifted.Request(
            lifted_command="go to a and then b, and always avoid c"))
        assert answer.success, answer.error
        assert are_equivalent(answer.lifted_ltl, "F(a & F b) & G !c")
        assert 0.5 <= answer.confidence <= 1.0

        answer = _call(client, TranslateLifted.Request(lifted_command=""))
        assert not answer.success and "empty" in answer.error

        answer = _call(client, TranslateLifted.Request(lifted_command="x" * 50_000))
        assert not answer.success and "no lifted symbol" in answer.error

        answer = _call(client, TranslateLifted.Request(lifted_command=" ".join(["a"] * 500)))
        assert not answer.success and "words" in answer.error

        answer = _call(client, TranslateLifted.Request(lifted_command="always avoid b"))
        assert answer.success and are_equivalent(answer.lifted_ltl, "G !b")
    finally:
        executor.shutdown()
        thread.join(timeout=5)
        client_node.destroy_node()
        node.destroy_node()
