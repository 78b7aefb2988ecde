"""The ``planner`` node: every ``grounded_ltl`` becomes a ``plan`` (feasible or a refusal).

A GroundedLTL marked ``superseded`` (a newer command arrived before it was answered) is not
planned: no plan is published for it, so the base never executes it. A plan carries the
command and sequence number of the GroundedLTL it answers.

Subscribes ``grounded_ltl`` (GroundedLTL), ``semantic_map`` (latched), ``robot_pose``
(PoseStamped; the nearest waypoint is the start); publishes ``plan`` (Plan); serves
``plan_task`` (PlanTask). Every name is relative (``apmdp_planner.names``). Planning itself
is ``apmdp_planner.core.planner.plan_task``.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import rclpy
from geometry_msgs.msg import PoseStamped
from lang2ltl2_ltl.errors import FormulaError
from lang2ltl2_msgs.msg import GroundedLTL, Plan, SemanticMap
from lang2ltl2_msgs.srv import PlanTask
from lang2ltl2_ros.parameters import declare_config, describe
from lang2ltl2_ros.qos import MAP_QOS, POSE_QOS, STREAM_QOS
from lang2ltl2_ros.spinning import spin_until_shutdown
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node

from apmdp_planner.conversions import graph_from_map_msg, plan_to_msg
from apmdp_planner.core.errors import PlannerError
from apmdp_planner.core.graph import WaypointGraph
from apmdp_planner.core.planner import PlanResult, plan_task
from apmdp_planner.names import (
    GROUNDED_LTL_TOPIC,
    MAP_TOPIC,
    PLAN_TASK_SERVICE,
    PLAN_TOPIC,
    ROBOT_POSE_TOPIC,
)

__all__ = ["PlannerConfig", "PlannerNode", "main"]

EXECUTOR_THREADS = 4


@dataclass(frozen=True)
class PlannerConfig:
    """Parameters of the planner node, read once."""

    start_waypoint: str = field(default="", metadata=describe(
        "start waypoint used until a robot_pose arrives; empty: the map's first"))
    explain_infeasible: bool = field(default=True, metadata=describe(
        "diagnose refusals (which conjuncts or landmarks make the task infeasible)"))


class PlannerNode(Node):
    """Answers grounded formulas with plans over the latest semantic map."""

    def __init__(self, **kwargs) -> None:
        super().__init__("planner", **kwargs)
        self.config = declare_config(self, PlannerConfig)
        self._lock = threading.Lock()
        self._graph: WaypointGraph | None = None
        self._pose: tuple[float, float] | None = None
        inputs = MutuallyExclusiveCallbackGroup()
        planning = MutuallyExclusiveCallbackGroup()
        self.plan_publisher = self.create_publisher(Plan, PLAN_TOPIC, STREAM_QOS)
        self.create_subscription(SemanticMap, MAP_TOPIC, self._on_map, MAP_QOS,
                                 callback_group=inputs)
        self.create_subscription(PoseStamped, ROBOT_POSE_TOPIC, self._on_pose, POSE_QOS,
                                 callback_group=inputs)
        grounded = self.create_subscription(
            GroundedLTL, GROUNDED_LTL_TOPIC, self._on_grounded, STREAM_QOS,
            callback_group=planning)
        service = self.create_service(
            PlanTask, PLAN_TASK_SERVICE, self._on_plan_task, callback_group=planning)
        self.get_logger().info(
            f"planner ready: {grounded.topic_name} -> {self.plan_publisher.topic_name}, "
            f"service {service.srv_name}")

    @property
    def has_map(self) -> bool:
        """Whether a semantic map has been received."""
        with self._lock:
            return self._graph is not None

    def _on_map(self, message: SemanticMap) -> None:
        try:
            graph = graph_from_map_msg(message)
        except (PlannerError, FormulaError) as error:
            self.get_logger().error(f"ignoring semantic map {message.name!r}: {error}")
            return
        with self._lock:
            self._graph = graph
        self.get_logger().info(
            f"map {message.name!r}: {len(graph.ids)} waypoints, "
            f"{len(graph.propositions)} landmarks")

    def _on_pose(self, message: PoseStamped) -> None:
        with self._lock:
            self._pose = (message.pose.position.x, message.pose.position.y)

    def plan(self, ltl_formula: str, start_waypoint: str = "") -> PlanResult:
        """Plan on the current map from ``start_waypoint`` or the robot's nearest waypoint."""
        with self._lock:
            graph, pose = self._graph, self._pose
        if graph is None:
            return PlanResult(False, "no semantic map received yet on /semantic_map; start the "
                                     "map server (ros2 run semantic_map map_server_node)",
                              ltl=ltl_formula)
        start = start_waypoint
        if not start:
            if pose is not None:
                start = graph.nearest_waypoint(*pose)
            elif self.config.start_waypoint:
                start = self.config.start_waypoint
            elif graph.ids:
                start = graph.ids[0]
            else:
                return PlanResult(False, "the semantic map has no waypoints", ltl=ltl_formula)
        try:
            return plan_task(ltl_formula, graph, start, explain=self.config.explain_infeasible)
        except (PlannerError, FormulaError) as error:  # a node never dies on bad input
            return PlanResult(False, str(error), ltl=ltl_formula)
        except (RuntimeError, ValueError, MemoryError) as error:  # e.g. Spot giving up
            return PlanResult(False, f"planning {ltl_formula!r} failed: {error}",
                              ltl=ltl_formula)

    def _on_grounded(self, message: GroundedLTL) -> None:
        if message.superseded:
            # A newer command arrived before this one was answered: it is never executed.
            self.get_logger().info(
                f"command #{message.sequence} {message.command[:80]!r} was superseded; "
                "not planned")
            return
        if not message.success:
            reason = message.error or "grounding failed without a reason"
            result = PlanResult(False, f"grounding failed: {reason}", ltl=message.ltl)
        elif not message.ltl.strip():
            result = PlanResult(False, "the grounded LTL formula is empty", ltl=message.ltl)
        else:
            result = self.plan(message.ltl)
        plan = plan_to_msg(result, command=message.command, ltl=message.ltl,
                           stamp=self.get_clock().now().to_msg(), sequence=message.sequence)
        self.plan_publisher.publish(plan)
        verdict = "plan" if result.feasible else f"refusal ({result.reason})"
        self.get_logger().info(f"{message.ltl!r} -> {verdict}")

    def _on_plan_task(self, request: PlanTask.Request, response: PlanTask.Response
                      ) -> PlanTask.Response:
        result = self.plan(request.ltl, request.start_waypoint)
        response.plan = plan_to_msg(result, ltl=request.ltl,
                                    stamp=self.get_clock().now().to_msg())
        return response


def main(args: list[str] | None = None) -> None:
    """Run the planner node."""
    rclpy.init(args=args)
    node = PlannerNode()
    spin_until_shutdown(node, MultiThreadedExecutor(num_threads=EXECUTOR_THREADS))


if __name__ == "__main__":
    main()
