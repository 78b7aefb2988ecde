"""The ``sim_base`` node: a simulated Spot base in the style of spot_ros2's GraphNav interface.

It walks the waypoint graph of the latched ``semantic_map`` at ``speed_mps``, publishes
``robot_pose`` (PoseStamped, frame ``map``) at ``publish_rate_hz``, executes every ``plan``
(lassos repeat their cycle until a new plan, ``stop`` or a ``navigate_to`` goal), steps a
TaskMonitor on every waypoint reached and publishes ``task_status``, which names the command
(text and /nl_command sequence number) of the plan being executed. ``set_edge_blocked``
marks an edge blocked; when the remaining route uses it, the base replans from the waypoint it
reaches next and the monitor's automaton states, or aborts with the planner's reason.

Motion rule: an edge being walked is always finished (a new plan, a stop, a cancel or a block
take effect at the next waypoint), so the base is always at a waypoint when a plan starts.

The execution logic is ``apmdp_planner.core.executor.PlanExecutor``; this node declares the
parameters, converts messages, drives the executor from its timer and callbacks, and publishes
what the executor's events say. Every name is relative (``apmdp_planner.names``).
"""

from __future__ import annotations

import itertools
import threading
import time
from dataclasses import dataclass, field

import rclpy
from geometry_msgs.msg import PoseStamped
from lang2ltl2_ltl.errors import FormulaError
from lang2ltl2_msgs.action import NavigateTo
from lang2ltl2_msgs.msg import Plan, SemanticMap, TaskStatus
from lang2ltl2_msgs.srv import SetEdgeBlocked
from lang2ltl2_ros.parameters import declare_config, describe
from lang2ltl2_ros.qos import MAP_QOS, POSE_QOS, STREAM_QOS
from lang2ltl2_ros.spinning import spin_until_shutdown
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.task import Future
from std_srvs.srv import Trigger

from apmdp_planner.conversions import (
    execution_status_to_msg,
    graph_from_map_msg,
    navigation_feedback_to_msg,
    plan_from_msg,
    pose_to_msg,
)
from apmdp_planner.core.errors import PlannerError
from apmdp_planner.core.execution_types import (
    EdgeChanged,
    Event,
    NavigationFeedback,
    NavigationFinished,
    StatusChanged,
)
from apmdp_planner.core.executor import PlanExecutor
from apmdp_planner.names import (
    MAP_TOPIC,
    NAVIGATE_TO_ACTION,
    PLAN_TOPIC,
    ROBOT_POSE_TOPIC,
    SET_EDGE_BLOCKED_SERVICE,
    STOP_SERVICE,
    TASK_STATUS_TOPIC,
)

__all__ = ["SimBaseConfig", "SimBaseNode", "main"]

EXECUTOR_THREADS = 4
STATUS_PERIOD_S = 1.0
#: The most periods one tick moves the base by (after a stall, it resumes, it does not jump).
MAX_TICK_PERIODS = 10


@dataclass(frozen=True)
class SimBaseConfig:
    """Parameters of the simulated base, read once."""

    speed_mps: float = field(default=20.0, metadata=describe(
        "walking speed along edges in metres per second"))
    start_waypoint: str = field(default="", metadata=describe(
        "waypoint the base starts at; empty: the map's first waypoint"))
    publish_rate_hz: float = field(default=20.0, metadata=describe(
        "rate of the motion update and of robot_pose"))


@dataclass
class _Navigation:
    """A running ``navigate_to`` goal: the future its execute coroutine awaits."""

    goal_handle: object
    goal: str
    done: Future = field(default_factory=Future)


class SimBaseNode(Node):
    """Simulated base: executes plans and navigate_to goals, monitors the formula."""

    def __init__(self, **kwargs) -> None:
        super().__init__("sim_base", **kwargs)
        self.config = declare_config(self, SimBaseConfig)
        if self.config.speed_mps <= 0 or self.config.publish_rate_hz <= 0:
            raise ValueError("speed_mps and publish_rate_hz must be positive")
        #: Serializes the executor's calls (timers, services and the action run in parallel).
        self._lock = threading.RLock()
        self.base = PlanExecutor(self.config.speed_mps, self.config.start_waypoint,
                                 logger=self.get_logger())
        self._goal_ids = itertools.count(1)
        #: navigate_to goals the executor has not finished yet, by the id it knows them by.
        self._navigations: dict[int, _Navigation] = {}

        motion = MutuallyExclusiveCallbackGroup()
        commands = MutuallyExclusiveCallbackGroup()
        actions = ReentrantCallbackGroup()
        self.pose_publisher = self.create_publisher(PoseStamped, ROBOT_POSE_TOPIC, POSE_QOS)
        self.status_publisher = self.create_publisher(TaskStatus, TASK_STATUS_TOPIC, STREAM_QOS)
        self.create_subscription(SemanticMap, MAP_TOPIC, self._on_map, MAP_QOS,
                                 callback_group=commands)
        self.create_subscription(Plan, PLAN_TOPIC, self._on_plan, STREAM_QOS,
                                 callback_group=commands)
        self.create_service(Trigger, STOP_SERVICE, self._on_stop, callback_group=commands)
        self.create_service(SetEdgeBlocked, SET_EDGE_BLOCKED_SERVICE, self._on_set_edge_blocked,
                            callback_group=commands)
        self._action_server = ActionServer(
            self, NavigateTo, NAVIGATE_TO_ACTION, execute_callback=self._execute_navigation,
            goal_callback=lambda _goal: GoalResponse.ACCEPT,
            cancel_callback=lambda _handle: CancelResponse.ACCEPT, callback_group=actions)
        self._period = 1.0 / self.config.publish_rate_hz
        #: When the motion last advanced (steady clock), so a late tick moves the base as far
        #: as the time that passed, not one period's worth.
        self._last_tick_s: float | None = None
        self.create_timer(self._period, self._on_tick, callback_group=motion)
        self.create_timer(STATUS_PERIOD_S, self._publish_status, callback_group=motion)

    # --- views of the executor's state (tests and introspection) ---------------------------

    @property
    def replan_count(self) -> int:
        """How many times a blocked edge made the base look for another route."""
        return self.base.replan_count

    @property
    def _at(self) -> str:
        return self.base.current_waypoint

    @property
    def _route(self) -> list[str]:
        return list(self.base.route)

    @property
    def _visited(self) -> list[str]:
        return list(self.base.visited)

    # --- inputs ------------------------------------------------------------------------------

    def _on_map(self, message: SemanticMap) -> None:
        try:
            graph = graph_from_map_msg(message)
        except (PlannerError, FormulaError) as error:
            self.get_logger().error(f"ignoring semantic map {message.name!r}: {error}")
            return
        with self._lock:
            self._publish_events(self.base.set_graph(graph, message.name))
        self._publish_pose()

    def _on_plan(self, message: Plan) -> None:
        result = plan_from_msg(message)
        with self._lock:
            self._publish_events(self.base.execute(result, message.command, message.sequence))

    def _on_stop(self, _request: Trigger.Request, response: Trigger.Response
                 ) -> Trigger.Response:
        with self._lock:
            self._publish_events(self.base.stop())
        response.success = True
        response.message = "stopping at the next waypoint"
        return response

    def _on_set_edge_blocked(self, request: SetEdgeBlocked.Request,
                             response: SetEdgeBlocked.Response) -> SetEdgeBlocked.Response:
        with self._lock:
            try:
                events = self.base.set_edge_blocked(request.from_id, request.to_id,
                                                    request.blocked)
            except PlannerError as error:
                response.success = False
                response.message = str(error)
                return response
            self._publish_events(events)
        uses = any(event.route_uses for event in events if isinstance(event, EdgeChanged))
        response.success = True
        state = "blocked" if request.blocked else "free again"
        response.message = f"edge {request.from_id}-{request.to_id} is {state}" + (
            "; the running plan uses it: replanning at the next waypoint"
            if request.blocked and uses else "")
        return response

    async def _execute_navigation(self, goal_handle) -> NavigateTo.Result:
        goal = goal_handle.request.waypoint_id
        navigation = _Navigation(goal_handle, goal)
        with self._lock:
            goal_id = next(self._goal_ids)
            self._navigations[goal_id] = navigation
            self._publish_events(self.base.navigate_to(goal, goal_id))
        success, text = await navigation.done
        result = NavigateTo.Result(success=success, message=text)
        if goal_handle.is_cancel_requested and not success:
            goal_handle.canceled()
        elif success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return result

    # --- motion ------------------------------------------------------------------------------

    def _on_tick(self) -> None:
        with self._lock:
            for goal_id, navigation in list(self._navigations.items()):
                if navigation.goal_handle.is_cancel_requested:
                    self._publish_events(self.base.cancel_navigation(goal_id))
            self._publish_events(self.base.tick(self._elapsed_s()))
        self._publish_pose()

    def _elapsed_s(self) -> float:
        """Seconds since the last tick (one period at the first), at most ``MAX_TICK_PERIODS``.

        A timer that fires late (a busy machine, a slow executor) so still drives the base at
        ``speed_mps``; the cap keeps a stalled process from jumping across the map.
        """
        now = time.monotonic()
        last, self._last_tick_s = self._last_tick_s, now
        if last is None:
            return self._period
        return min(max(now - last, 0.0), MAX_TICK_PERIODS * self._period)

    # --- outputs -----------------------------------------------------------------------------

    def _publish_events(self, events: list[Event]) -> None:
        """Publish what the executor's events say (called with the lock held)."""
        for event in events:
            if isinstance(event, StatusChanged):
                self.status_publisher.publish(execution_status_to_msg(
                    event.status, stamp=self.get_clock().now().to_msg()))
            elif isinstance(event, NavigationFeedback):
                navigation = self._navigations.get(event.goal_id)
                if navigation is not None:
                    navigation.goal_handle.publish_feedback(navigation_feedback_to_msg(event))
            elif isinstance(event, NavigationFinished):
                navigation = self._navigations.pop(event.goal_id, None)
                if navigation is not None and not navigation.done.done():
                    navigation.done.set_result((event.success, event.message))

    def _publish_status(self) -> None:
        with self._lock:
            status = execution_status_to_msg(self.base.status,
                                             stamp=self.get_clock().now().to_msg())
        self.status_publisher.publish(status)

    def _publish_pose(self) -> None:
        with self._lock:
            x, y = self.base.position
            has_map = self.base.graph is not None
        if not has_map:
            return
        self.pose_publisher.publish(pose_to_msg(x, y, stamp=self.get_clock().now().to_msg()))


def main(args: list[str] | None = None) -> None:
    """Run the simulated base."""
    rclpy.init(args=args)
    node = SimBaseNode()
    spin_until_shutdown(node, MultiThreadedExecutor(num_threads=EXECUTOR_THREADS))


if __name__ == "__main__":
    main()
