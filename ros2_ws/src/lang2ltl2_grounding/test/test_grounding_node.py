"""The grounding node over fake module services: success, module error, missing node, timeout.

The fakes serve ``/srer/recognize``, ``/lt/translate``, ``/reg/ground`` and ``/spg/ground`` in
the test's own rclpy context, so the node's adapters and the core orchestration they feed are
tested without any model.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack
from dataclasses import dataclass, field
from typing import Any

import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from lang2ltl2_grounding.nodes.grounding_node import GroundingNode
from lang2ltl2_ltl.spot_adapter import are_equivalent
from lang2ltl2_msgs.msg import CandidateList, GroundedLTL, LandmarkCandidate, SpatialPredicate
from lang2ltl2_msgs.msg import SemanticMap as SemanticMapMsg
from lang2ltl2_msgs.msg import SymbolGrounding as SymbolGroundingMsg
from lang2ltl2_msgs.srv import (
    GroundCommand,
    GroundReferringExpressions,
    GroundSpatialPredicate,
    RecognizeSpatialReferences,
    TranslateLifted,
)
from lang2ltl2_ros.qos import MAP_QOS, POSE_QOS, STREAM_QOS
from lang2ltl2_ros.spinning import spinning
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from semantic_map.names import MAP_TOPIC
from std_msgs.msg import String

COMMAND = "go to the bakery near the park"
LT_ERROR = "lt: cannot translate 'fly to a'; say where to go, e.g. 'go to the bakery'"
SLOW_SRER_S = 0.5
RANKS = {"the bakery": [("bakery", 0.9), ("cafe", 0.5)], "the park": [("common", 0.7)]}


@dataclass
class FakeModules:
    """In-process srer, lt, reg and spg services that record what they were asked."""

    node: Node
    reg_requests: list[GroundReferringExpressions.Request] = field(default_factory=list)
    spg_requests: list[GroundSpatialPredicate.Request] = field(default_factory=list)
    #: Answer one candidate list short, as a buggy reg node would.
    reg_one_short: bool = False

    def serve(self, *steps: str) -> None:
        services = {
            "srer": (RecognizeSpatialReferences, "/srer/recognize", self._recognize),
            "lt": (TranslateLifted, "/lt/translate", self._translate),
            "reg": (GroundReferringExpressions, "/reg/ground", self._rank),
            "spg": (GroundSpatialPredicate, "/spg/ground", self._ground),
        }
        for step in steps:
            self.node.create_service(*services[step])

    def _recognize(self, request: Any, response: Any) -> Any:
        if "slowly" in request.command:  # a command that takes a while (latest-wins test)
            time.sleep(SLOW_SRER_S)
        verb = request.command.split()[0]  # "go", or "fly", which lt refuses
        response.success = True
        response.lifted_command = f"{verb} to a"
        response.predicates = [SpatialPredicate(
            symbol="a", expression="the bakery near the park", relation="near",
            figure="the bakery", grounds=["the park"])]
        return response

    def _translate(self, request: Any, response: Any) -> Any:
        if request.lifted_command.startswith("fly"):
            response.success, response.error = False, LT_ERROR
            return response
        response.success, response.lifted_ltl, response.confidence = True, "F a", 0.9
        return response

    def _rank(self, request: Any, response: Any) -> Any:
        self.reg_requests.append(request)
        response.success = True
        response.results = [
            CandidateList(expression=expression, candidates=[
                LandmarkCandidate(landmark_id=i, score=s) for i, s in RANKS[expression]])
            for expression in request.expressions]
        if self.reg_one_short:
            response.results = response.results[:-1]
        return response

    def _ground(self, request: Any, response: Any) -> Any:
        self.spg_requests.append(request)
        best = request.figure_candidates.candidates[0]
        response.success = True
        response.grounding = SymbolGroundingMsg(
            symbol=request.predicate.symbol, expression=request.predicate.expression,
            landmark_id=best.landmark_id, score=best.score,
            candidates=request.figure_candidates.candidates)
        return response


@dataclass
class Graph:
    """The grounding node, the fakes, and a helper node with the public contract's ends."""

    node: GroundingNode
    fakes: FakeModules
    helper: Node
    client: Any
    commands: Any
    published: list[GroundedLTL]


@pytest.fixture()
def start_graph(context: rclpy.context.Context) -> Iterator[Callable[..., Graph]]:
    """Return a function starting the graph with the given fake services and parameters."""
    started = ExitStack()  # unwinds each graph: spin loop joined, then nodes destroyed

    def start(serve: tuple[str, ...] = ("srer", "lt", "reg", "spg"),
              parameters: tuple[Parameter, ...] = ()) -> Graph:
        node = GroundingNode(context=context, parameter_overrides=list(parameters))
        fakes = FakeModules(rclpy.create_node("fake_modules", context=context))
        fakes.serve(*serve)
        helper = rclpy.create_node("grounding_test_helper", context=context)
        published: list[GroundedLTL] = []
        helper.create_subscription(GroundedLTL, "/grounded_ltl", published.append, STREAM_QOS)
        executor = MultiThreadedExecutor(num_threads=4, context=context)
        for each in (node, fakes.node, helper):
            executor.add_node(each)
        for each in (node, fakes.node, helper):
            started.callback(each.destroy_node)
        started.enter_context(spinning(executor))
        client = helper.create_client(GroundCommand, "/ground_command")
        assert client.wait_for_service(timeout_sec=10.0)
        for step in serve:  # the node's clients see the fakes before the first command
            assert getattr(node, f"_{step}").wait_for_service(timeout_sec=10.0), step
        commands = helper.create_publisher(String, "/nl_command", STREAM_QOS)
        _wait(lambda: commands.get_subscription_count() > 0, "the /nl_command subscription")
        _wait(lambda: node._publisher.get_subscription_count() > 0, "the /grounded_ltl reader")
        return Graph(node, fakes, helper, client, commands, published)

    yield start
    started.close()


def _wait(condition: Callable[[], bool], what: str, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.02)


def _ground(graph: Graph, call_service: Callable[..., Any], command: str) -> Any:
    return call_service(graph.client, GroundCommand.Request(command=command), timeout=20.0)


def test_success_uses_map_name_pose_and_one_reg_batch(
        start_graph: Callable[..., Graph], call_service: Callable[..., Any]) -> None:
    graph = start_graph()
    maps = graph.helper.create_publisher(SemanticMapMsg, MAP_TOPIC, MAP_QOS)
    maps.publish(SemanticMapMsg(name="fake_town"))
    _wait(lambda: graph.node._map_name == "fake_town", "the latched map")
    poses = graph.helper.create_publisher(PoseStamped, "/robot_pose", POSE_QOS)
    pose = PoseStamped()
    pose.pose.position.x, pose.pose.position.y = 3.0, 4.0

    def pose_arrived() -> bool:
        poses.publish(pose)
        return graph.node._robot_xy == (3.0, 4.0)

    _wait(pose_arrived, "the robot pose")

    answer = _ground(graph, call_service, f"  {COMMAND} ")
    assert answer.success, answer.error
    assert answer.error == ""
    result = answer.result
    assert result.success and result.command == f"  {COMMAND} "
    assert result.lifted_command == "go to a" and are_equivalent(result.lifted_ltl, "F a")
    assert are_equivalent(result.ltl, "F bakery")
    assert result.map_name == "fake_town"
    assert [(g.symbol, g.landmark_id) for g in result.groundings] == [("a", "bakery")]
    assert [p.relation for p in result.spatial_predicates] == ["near"]

    # REG: one batch, figure then grounds, with the node's top_k.
    [reg] = graph.fakes.reg_requests
    assert list(reg.expressions) == ["the bakery", "the park"] and reg.top_k == 10
    # SPG: the predicate, its candidate lists named by their phrases, the robot position.
    [spg] = graph.fakes.spg_requests
    assert spg.predicate.symbol == "a" and spg.predicate.relation == "near"
    assert spg.figure_candidates.expression == "the bakery"
    assert [c.landmark_id for c in spg.figure_candidates.candidates] == ["bakery", "cafe"]
    assert [c.expression for c in spg.ground_candidates] == ["the park"]
    assert (spg.robot_position.x, spg.robot_position.y) == (3.0, 4.0)

    # The same grounding for a /nl_command message, published on /grounded_ltl.
    graph.commands.publish(String(data=COMMAND))
    _wait(lambda: len(graph.published) == 1, "the /grounded_ltl message")
    assert graph.published[0].success and graph.published[0].ltl == result.ltl


def test_a_module_error_is_passed_through_and_published(
        start_graph: Callable[..., Graph], call_service: Callable[..., Any]) -> None:
    graph = start_graph()
    answer = _ground(graph, call_service, "fly to the bakery near the park")
    assert not answer.success and answer.error == LT_ERROR
    assert not answer.result.success and answer.result.error == LT_ERROR
    assert graph.fakes.reg_requests == []  # the orchestration stopped at LT

    graph.commands.publish(String(data="fly to the bakery near the park"))
    _wait(lambda: len(graph.published) == 1, "the failure on /grounded_ltl")
    failure = graph.published[0]
    assert not failure.success and failure.error == LT_ERROR
    assert failure.command == "fly to the bakery near the park" and failure.ltl == ""

    # An invalid command is refused by the core before any module is asked.
    answer = _ground(graph, call_service, "   ")
    assert not answer.success and "the command is empty" in answer.error

    # A module answering nonsense is an internal error; the node answers and keeps running.
    graph.fakes.reg_one_short = True
    answer = _ground(graph, call_service, COMMAND)
    assert not answer.success
    assert answer.error.startswith("internal error while grounding (RuntimeError:")
    assert "the node keeps running" in answer.error
    graph.fakes.reg_one_short = False
    assert _ground(graph, call_service, COMMAND).success


def test_a_missing_module_node_is_named(
        start_graph: Callable[..., Graph], call_service: Callable[..., Any]) -> None:
    graph = start_graph(serve=("srer", "lt", "reg"))
    answer = _ground(graph, call_service, COMMAND)
    assert not answer.success
    assert answer.error.startswith(
        "the spg node is not running (service /spg/ground has no server)")
    assert len(graph.fakes.reg_requests) == 1


def test_a_module_node_that_does_not_answer_times_out(
        context: rclpy.context.Context, start_graph: Callable[..., Graph],
        call_service: Callable[..., Any]) -> None:
    # A reg server that exists but is never spun: requests reach it and are never answered.
    stalled = rclpy.create_node("stalled_reg", context=context)
    stalled.create_service(GroundReferringExpressions, "/reg/ground", lambda q, r: r)
    try:
        graph = start_graph(serve=("srer", "lt", "spg"),
                            parameters=(Parameter("service_timeout_s", value=1.0),))
        assert graph.node._reg.wait_for_service(timeout_sec=10.0)
        started = time.monotonic()
        answer = _ground(graph, call_service, COMMAND)
        assert 0.9 < time.monotonic() - started < 10.0
        assert not answer.success
        assert answer.error.startswith("the reg node did not answer within 1 s")
        assert graph.fakes.spg_requests == []

        # The node still answers the next command (and the next timeout) afterwards.
        answer = _ground(graph, call_service, "fly to the bakery near the park")
        assert not answer.success and answer.error == LT_ERROR
    finally:
        stalled.destroy_node()


def test_latest_command_wins_only_the_second_is_executed(
        start_graph: Callable[..., Graph], context: rclpy.context.Context) -> None:
    """Two nl_commands 20 ms apart: the first is answered superseded and never executed."""
    from apmdp_planner.nodes.planner_node import PlannerNode
    from apmdp_planner.nodes.sim_base_node import SimBaseNode
    from lang2ltl2_msgs.msg import Plan, TaskStatus
    from semantic_map.conversions import map_to_msg
    from semantic_map.core.model import Edge, Landmark, SemanticMap, Waypoint

    graph = start_graph()
    planner = PlannerNode(context=context)
    base = SimBaseNode(context=context, parameter_overrides=[
        Parameter("speed_mps", value=5.0), Parameter("start_waypoint", value="w0")])
    plans: list[Plan] = []
    statuses: list[TaskStatus] = []
    graph.helper.create_subscription(Plan, "/plan", plans.append, STREAM_QOS)
    graph.helper.create_subscription(TaskStatus, "/task_status", statuses.append, STREAM_QOS)
    town = SemanticMap(
        "town", {f"w{i}": Waypoint(f"w{i}", 10.0 * i, 0.0) for i in range(3)},
        [Edge("w0", "w1", 10.0), Edge("w1", "w2", 10.0)],
        {"bakery": Landmark("bakery", "Bakery", {"shop": "bakery"}, 20.0, 1.0, "w2"),
         "cafe": Landmark("cafe", "Cafe", {"amenity": "cafe"}, 10.0, 1.0, "w1")})
    maps = graph.helper.create_publisher(SemanticMapMsg, MAP_TOPIC, MAP_QOS)
    maps.publish(map_to_msg(town, include_images=False))
    executor = MultiThreadedExecutor(num_threads=4, context=context)
    executor.add_node(planner)
    executor.add_node(base)
    try:
        with spinning(executor):
            _wait(lambda: planner.has_map and base.base.graph is not None, "the map")
            planner_input = graph.node._publisher
            _wait(lambda: planner_input.get_subscription_count() >= 2, "the planner")
            _wait(lambda: planner.plan_publisher.get_subscription_count() >= 2, "the base")
            first, second = f"go slowly to {COMMAND[6:]}", COMMAND
            graph.commands.publish(String(data=first))
            time.sleep(0.02)
            graph.commands.publish(String(data=second))
            _wait(lambda: len(graph.published) == 2, "both answers on /grounded_ltl")
            by_command = {m.command: m for m in graph.published}
            assert by_command[first].sequence + 1 == by_command[second].sequence
            assert by_command[first].superseded and not by_command[first].success
            assert "superseded" in by_command[first].error
            assert by_command[second].success and not by_command[second].superseded
            _wait(lambda: any(s.sequence == by_command[second].sequence
                              and s.state == TaskStatus.DONE for s in statuses),
                  "the base to finish the second command")
            time.sleep(SLOW_SRER_S)  # anything about the first would have arrived by now
    finally:
        planner.destroy_node()
        base.destroy_node()
    assert [(p.command, p.sequence) for p in plans] == [
        (second, by_command[second].sequence)], "only the second command is planned"
    executing = {(s.command, s.sequence) for s in statuses if s.state == TaskStatus.RUNNING}
    assert executing == {(second, by_command[second].sequence)}
    assert all(s.command != first for s in statuses)
