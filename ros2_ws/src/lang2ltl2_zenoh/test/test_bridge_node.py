"""Node tier: two bridges in two private rclpy contexts (two ROS domains) joined by zenoh.

The "server" context holds a stand-in ground_command service (it answers with a formula made
from the command, so each answer is traceable) and a bridge serving it; the "robot" context
(namespace robot1, another domain) holds a bridge grounding over zenoh. What crosses is checked
from both sides: ROS topics and services, and zenoh keys decoded with rosbags.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from typing import Any

import pytest

rclpy = pytest.importorskip("rclpy")

from lang2ltl2_msgs.msg import GroundedLTL  # noqa: E402
from lang2ltl2_msgs.srv import GroundCommand  # noqa: E402
from lang2ltl2_ros.qos import STREAM_QOS  # noqa: E402
from lang2ltl2_ros.spinning import spinning  # noqa: E402
from lang2ltl2_zenoh.core import cdr  # noqa: E402
from lang2ltl2_zenoh.core.errors import BridgeConfigError  # noqa: E402
from lang2ltl2_zenoh.core.session import SessionSettings, open_session  # noqa: E402
from lang2ltl2_zenoh.nodes.zenoh_bridge_node import ZenohBridgeNode  # noqa: E402
from rclpy.executors import MultiThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from zenoh_support import endpoint, free_port, wait_for  # noqa: E402

SERVER_DOMAIN = int(os.environ["ROS_DOMAIN_ID"])
ROBOT_DOMAIN = SERVER_DOMAIN + 100
LIMIT = 4096


class StandInGrounding(Node):
    """Answers ground_command with ``F <first word>`` and records the commands."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("grounding", **kwargs)
        self.commands: list[str] = []
        self.create_service(GroundCommand, "ground_command", self._answer)

    def _answer(self, request: GroundCommand.Request,
                response: GroundCommand.Response) -> GroundCommand.Response:
        self.commands.append(request.command)
        word = request.command.split()[-1] if request.command.split() else ""
        response.success = bool(word)
        response.error = "" if word else "the command is empty; say where to go"
        response.result = GroundedLTL(command=request.command, success=response.success,
                                      error=response.error, ltl=f"F {word}" if word else "")
        return response


class Probe(Node):
    """The robot side's test node: publishes commands, records grounded_ltl."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("probe", namespace="robot1", **kwargs)
        self.commands = self.create_publisher(String, "nl_command", STREAM_QOS)
        self.grounded: list[GroundedLTL] = []
        self.heard: list[str] = []
        self.create_subscription(GroundedLTL, "grounded_ltl", self.grounded.append, STREAM_QOS)
        self.create_subscription(String, "nl_command", lambda m: self.heard.append(m.data),
                                 STREAM_QOS)
        self.ground = self.create_client(GroundCommand, "ground_command")

    def call(self, command: str) -> GroundCommand.Response:
        assert self.ground.wait_for_service(timeout_sec=15.0)
        future = self.ground.call_async(GroundCommand.Request(command=command))
        assert wait_for(future.done, 30.0)
        return future.result()


class Side:
    """One private rclpy context (one ROS domain) with its nodes, spinning."""

    def __init__(self, domain: int) -> None:
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.executor = MultiThreadedExecutor(num_threads=6, context=self.context)
        self.nodes: list[Node] = []
        self._spin = spinning(self.executor)
        self._spin.__enter__()

    def add(self, node: Node) -> Any:
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def remove(self, node: Node) -> None:
        self.executor.remove_node(node)
        self.nodes.remove(node)
        node.destroy_node()

    def close(self) -> None:
        self._spin.__exit__(None, None, None)
        for node in self.nodes:
            node.destroy_node()
        rclpy.shutdown(context=self.context)


def server_bridge(side: Side, port: int) -> ZenohBridgeNode:
    return side.add(ZenohBridgeNode(context=side.context, parameter_overrides=[
        Parameter("listen", value=endpoint(port)), Parameter("export_topics", value=""),
        Parameter("import_topics", value=""), Parameter("max_payload_bytes", value=LIMIT)]))


@pytest.fixture
def fleet() -> Iterator[dict[str, Any]]:
    port = free_port()
    server, robot = Side(SERVER_DOMAIN), Side(ROBOT_DOMAIN)
    try:
        grounding = server.add(StandInGrounding(context=server.context))
        bridge = server_bridge(server, port)
        robot_bridge = robot.add(ZenohBridgeNode(
            context=robot.context, namespace="robot1", parameter_overrides=[
                Parameter("connect", value=endpoint(port)),
                Parameter("serve_ground_command", value=False),
                Parameter("ground_over_zenoh", value=True),
                Parameter("query_timeout_s", value=10.0),
                Parameter("max_payload_bytes", value=LIMIT)]))
        probe = robot.add(Probe(context=robot.context))
        monitor = open_session(SessionSettings(mode="client", connect=(endpoint(port),),
                                               exit_on_failure=True))
        seen: list[tuple[str, bytes]] = []
        monitor.declare_subscriber(
            "lang2ltl2/**", lambda s: seen.append((str(s.key_expr), s.payload.to_bytes())))
        assert wait_for(lambda: probe.commands.get_subscription_count() > 1
                        and probe.ground.service_is_ready())
        assert wait_for(lambda: _grounds(probe), 20.0), "the robot bridge never reached the server"
        yield {"port": port, "server": server, "robot": robot, "grounding": grounding,
               "bridge": bridge, "robot_bridge": robot_bridge, "probe": probe,
               "monitor": monitor, "seen": seen}
        monitor.close()
    finally:
        robot.close()
        server.close()


def _grounds(probe: Probe) -> bool:
    return probe.call("go to warmup").success


def test_a_robot_command_is_grounded_by_the_server_and_exported_as_cdr(fleet) -> None:
    probe, seen = fleet["probe"], fleet["seen"]
    probe.commands.publish(String(data="go to the bakery"))
    assert wait_for(lambda: any(g.command == "go to the bakery" for g in probe.grounded))
    (result,) = [g for g in probe.grounded if g.command == "go to the bakery"]
    assert result.success and result.ltl == "F bakery" and result.sequence == 1
    assert "go to the bakery" in fleet["grounding"].commands
    assert wait_for(lambda: any(k == "lang2ltl2/robot1/grounded_ltl" for k, _ in seen))
    payload = next(p for k, p in seen if k == "lang2ltl2/robot1/grounded_ltl")
    decoded = cdr.decode(payload, "lang2ltl2_msgs/msg/GroundedLTL")  # rosbags reads it
    assert decoded.ltl == "F bakery" and decoded.command == "go to the bakery"


def test_a_command_put_on_the_robot_key_reaches_the_robot_graph_only_once(fleet) -> None:
    probe, monitor = fleet["probe"], fleet["monitor"]
    monitor.put("lang2ltl2/robot1/nl_command", serialize_message(String(data="go to the bank")))
    assert wait_for(lambda: any(g.command == "go to the bank" for g in probe.grounded))
    assert probe.heard.count("go to the bank") == 1
    assert [g.ltl for g in probe.grounded if g.command == "go to the bank"] == ["F bank"]


def test_oversized_or_malformed_payloads_and_unlisted_keys_are_refused(fleet) -> None:
    probe, monitor, seen = fleet["probe"], fleet["monitor"], fleet["seen"]
    monitor.put("lang2ltl2/robot1/nl_command",
                serialize_message(String(data="go to " + "x" * LIMIT)))
    monitor.put("lang2ltl2/robot1/nl_command", b"\x00\x01\x00\x00garbage")
    monitor.put("lang2ltl2/robot1/semantic_map", serialize_message(String(data="go to nowhere")))
    monitor.put("lang2ltl2/robot1/nl_command", serialize_message(String(data="go to the end")))
    assert wait_for(lambda: "go to the end" in probe.heard)
    assert probe.heard == ["go to the end"]  # the oversized and malformed ones never arrived
    answer = probe.call("go to " + "y" * LIMIT)
    assert not answer.success and "over the limit" in answer.error
    # The only queryable anywhere is the server's ground_command (it refuses an empty query).
    replies = list(monitor.get("lang2ltl2/**", timeout=3.0))
    assert replies and all(r.ok is None and "no payload" in r.err.payload.to_string()
                           for r in replies)
    assert probe.count_publishers("/robot1/semantic_map") == 0
    assert {key for key, _ in seen if key != "lang2ltl2/robot1/semantic_map"} <= {
        "lang2ltl2/robot1/nl_command", "lang2ltl2/robot1/grounded_ltl"}


def test_the_robot_says_when_the_server_is_gone_and_grounds_again_when_it_is_back(
        fleet) -> None:
    server, probe = fleet["server"], fleet["probe"]
    server.remove(fleet["bridge"])
    assert wait_for(lambda: "no grounding server is reachable" in probe.call("go to a").error,
                    20.0)
    probe.commands.publish(String(data="go to the lost place"))
    assert wait_for(lambda: any(g.command == "go to the lost place" for g in probe.grounded))
    lost = next(g for g in probe.grounded if g.command == "go to the lost place")
    assert not lost.success and "lang2ltl2/ground_command" in lost.error
    server_bridge(server, fleet["port"])
    assert wait_for(lambda: probe.call("go to the park").success, 30.0)
    assert probe.call("go to the park").result.ltl == "F park"


def test_a_bridge_naming_a_name_off_the_allow_list_does_not_start() -> None:
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=SERVER_DOMAIN)
    try:
        with pytest.raises(BridgeConfigError, match="semantic_map"):
            ZenohBridgeNode(context=context, parameter_overrides=[
                Parameter("listen", value=endpoint(free_port())),
                Parameter("export_topics", value="plan,semantic_map")])
    finally:
        rclpy.shutdown(context=context)
