"""The map_server node: a late subscriber gets the latched map; GetMap; switching maps."""

from __future__ import annotations

import os
import shutil
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

# conftest.py has set the domain id of this run and the loopback-only settings.
assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
DOMAIN_ID = int(os.environ["ROS_DOMAIN_ID"])

import rclpy  # noqa: E402
from lang2ltl2_msgs.msg import SemanticMap as SemanticMapMsg  # noqa: E402
from lang2ltl2_msgs.srv import GetMap  # noqa: E402
from lang2ltl2_ros.qos import MAP_QOS  # noqa: E402
from lang2ltl2_ros.spinning import spinning  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from semantic_map.conversions import map_from_msg  # noqa: E402
from semantic_map.core.cities import build_city  # noqa: E402
from semantic_map.core.paths import bundled_map_path  # noqa: E402
from semantic_map.core.storage import load_map  # noqa: E402
from semantic_map.nodes.map_server_node import MapServer  # noqa: E402


@pytest.fixture()
def context() -> Iterator[rclpy.context.Context]:
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def _wait(predicate, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.02)
    return predicate()


def test_late_subscriber_gets_latched_map_and_switching(context, tmp_path: Path) -> None:
    city = tmp_path / "city4"
    build_city("city4", city)
    start = time.monotonic()
    server = MapServer(context=context, parameter_overrides=[
        Parameter("map_path", value=str(city))])
    client_node = rclpy.create_node("map_listener", context=context)
    with spinning(SingleThreadedExecutor(context=context)) as executor:
        executor.add_node(server)
        executor.add_node(client_node)
        received: list[SemanticMapMsg] = []
        client_node.create_subscription(SemanticMapMsg, "semantic_map", received.append,
                                        MAP_QOS)
        assert _wait(lambda: len(received) >= 1), "no latched map received"
        first_latency = time.monotonic() - start
        assert first_latency < 3.0
        assert map_from_msg(received[0]) == load_map(city)
        assert sum(len(lm.images) for lm in received[0].landmarks) > 50

        client = client_node.create_client(GetMap, "get_map")
        assert client.wait_for_service(timeout_sec=5.0)
        future = client.call_async(GetMap.Request(landmark_ids=["red_bicycle"],
                                                  include_images=False))
        assert _wait(future.done)
        answer = future.result()
        assert answer.success and [lm.id for lm in answer.map.landmarks] == ["red_bicycle"]
        future = client.call_async(GetMap.Request(landmark_ids=["nope"]))
        assert _wait(future.done)
        assert not future.result().success and "nope" in future.result().error

        # A broken map is refused with the reason; the old map stays served.
        broken = tmp_path / "broken"
        shutil.copytree(city, broken)
        shutil.rmtree(broken / "images")
        result = server.set_parameters([Parameter("map_path", value=str(broken))])[0]
        assert not result.successful and "missing image" in result.reason
        assert server.get_parameter("map_path").value == str(city)
        assert server.served_map is not None and server.served_map.name == "city4"

        # A good map replaces it and is published.
        result = server.set_parameters([Parameter("map_path", value="boston")])[0]
        assert result.successful, result.reason
        assert _wait(lambda: any(m.name == "boston" for m in received))
        assert "panera_bread" in {lm.id for lm in received[-1].landmarks}

        late = rclpy.create_node("late_listener", context=context)
        late_received: list[SemanticMapMsg] = []
        late.create_subscription(SemanticMapMsg, "semantic_map", late_received.append, MAP_QOS)
        executor.add_node(late)
        assert _wait(lambda: len(late_received) >= 1)
        assert late_received[0].name == "boston" and len(late_received) == 1
    server.destroy_node()
    client_node.destroy_node()
    late.destroy_node()


def test_default_is_bundled_boston(context) -> None:
    server = MapServer(context=context)
    assert server.served_map == load_map(bundled_map_path())
    server.destroy_node()
