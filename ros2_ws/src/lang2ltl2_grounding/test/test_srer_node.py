"""The srer node: /srer/recognize answers, bad input gets success=false, the node keeps going."""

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
from lang2ltl2_grounding.nodes.srer_node import SrerNode  # noqa: E402
from lang2ltl2_msgs.srv import RecognizeSpatialReferences  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402


@pytest.fixture()
def context() -> Iterator[rclpy.context.Context]:
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def _call(client, executor_thread_ok, request, timeout: float = 20.0):  # noqa: ANN001, ANN202
    future = client.call_async(request)
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    assert done.wait(timeout), "no answer from /srer/recognize"
    return future.result()


def test_srer_node_serves_recognize(context: rclpy.context.Context) -> None:
    node = SrerNode(context=context)
    client_node = rclpy.create_node("srer_test_client", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(client_node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        client = client_node.create_client(RecognizeSpatialReferences, "/srer/recognize")
        assert client.wait_for_service(timeout_sec=10.0)
        request = RecognizeSpatialReferences.Request()

        request.command = ("go to Panera Bread and then the supermarket, and always avoid "
                           "Happy Lamb Hot Pot")
        answer = _call(client, thread, request)
        assert answer.success, answer.error
        assert answer.lifted_command == "go to a and then b, and always avoid c"
        assert [(p.symbol, p.figure) for p in answer.predicates] == [
            ("a", "Panera Bread"), ("b", "the supermarket"), ("c", "Happy Lamb Hot Pot")]

        request.command = ""
        answer = _call(client, thread, request)
        assert not answer.success and "the command is empty" in answer.error

        request.command = "x" * 50_000
        answer = _call(client, thread, request)
        assert not answer.success and "limit of 2000" in answer.error

        request.command = "visit the red car to the right of the bakery"
        answer = _call(client, thread, request)
        assert answer.success, answer.error
        predicate = answer.predicates[0]
        assert (predicate.relation, predicate.figure, list(predicate.grounds)) == (
            "right of", "red car", ["bakery"])
    finally:
        executor.shutdown()
        thread.join(timeout=5)
        client_node.destroy_node()
        node.destroy_node()
