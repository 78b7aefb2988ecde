"""The one place where planner core types meet lang2ltl2_msgs messages."""

from __future__ import annotations

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from lang2ltl2_msgs.action import NavigateTo
from lang2ltl2_msgs.msg import Plan, SemanticMap, TaskStatus, WaypointLabels

from apmdp_planner.core.execution_types import ExecutionStatus, NavigationFeedback, TaskState
from apmdp_planner.core.graph import WaypointGraph
from apmdp_planner.core.planner import PlanResult

__all__ = [
    "execution_status_to_msg",
    "graph_from_map_msg",
    "navigation_feedback_to_msg",
    "plan_from_msg",
    "plan_to_msg",
    "pose_to_msg",
    "status_msg",
]

#: TaskStatus states by name (the message's constants).
STATE_NAMES = {
    TaskStatus.IDLE: "IDLE", TaskStatus.RUNNING: "RUNNING",
    TaskStatus.DONE: "DONE", TaskStatus.ABORTED: "ABORTED",
}

#: The executor's states as TaskStatus constants.
TASK_STATES = {
    TaskState.IDLE: TaskStatus.IDLE, TaskState.RUNNING: TaskStatus.RUNNING,
    TaskState.DONE: TaskStatus.DONE, TaskState.ABORTED: TaskStatus.ABORTED,
}


def plan_to_msg(result: PlanResult, command: str = "", ltl: str = "",
                stamp: Time | None = None, frame_id: str = "map", sequence: int = 0) -> Plan:
    """Return the ``lang2ltl2_msgs/Plan`` of a PlanResult; ``ltl`` defaults to the result's.

    ``command`` and ``sequence`` are those of the GroundedLTL the plan answers.
    """
    message = Plan()
    if stamp is not None:
        message.header.stamp = stamp
    message.header.frame_id = frame_id
    message.command = command
    message.sequence = int(sequence)
    message.ltl = ltl or result.ltl
    message.feasible = bool(result.feasible)
    message.reason = result.reason
    message.waypoints = list(result.waypoints)
    message.cycle = list(result.cycle)
    message.is_lasso = bool(result.cycle)
    message.labels = [
        WaypointLabels(waypoint_id=waypoint, propositions=list(props))
        for waypoint, props in zip(list(result.waypoints) + list(result.cycle), result.labels,
                                   strict=False)
    ]
    message.cost = float(result.cost)
    return message


def plan_from_msg(message: Plan) -> PlanResult:
    """Return the PlanResult a ``lang2ltl2_msgs/Plan`` holds."""
    return PlanResult(
        feasible=bool(message.feasible),
        reason=message.reason,
        waypoints=tuple(message.waypoints),
        cycle=tuple(message.cycle),
        is_lasso=bool(message.cycle),
        labels=tuple(tuple(item.propositions) for item in message.labels),
        cost=float(message.cost),
        ltl=message.ltl,
    )


def graph_from_map_msg(message: SemanticMap) -> WaypointGraph:
    """Return the WaypointGraph of a ``lang2ltl2_msgs/SemanticMap`` (images are not needed).

    Raises PlannerError when an edge or landmark names a waypoint the message lacks.
    """
    positions = {w.id: (w.pose.position.x, w.pose.position.y) for w in message.waypoints}
    edges = [(e.from_id, e.to_id, e.length) for e in message.edges]
    labels: dict[str, set[str]] = {}
    landmark_waypoints = {}
    for landmark in message.landmarks:
        landmark_waypoints[landmark.id] = landmark.waypoint_id
        if landmark.waypoint_id in positions:
            labels.setdefault(landmark.waypoint_id, set()).add(landmark.id)
    return WaypointGraph(positions, edges, labels, landmark_waypoints)


def status_msg(state: int, ltl: str = "", current_waypoint: str = "",
               visited: list[str] | None = None, automaton_state: int = -1,
               progress: str = "", message: str = "", stamp: Time | None = None,
               command: str = "", sequence: int = 0) -> TaskStatus:
    """Return a ``lang2ltl2_msgs/TaskStatus``."""
    status = TaskStatus()
    if stamp is not None:
        status.header.stamp = stamp
    status.header.frame_id = "map"
    status.state = state
    status.ltl = ltl
    status.current_waypoint = current_waypoint
    status.visited = list(visited or [])
    status.automaton_state = int(automaton_state)
    status.progress = progress
    status.message = message
    status.command = command
    status.sequence = int(sequence)
    return status


def execution_status_to_msg(status: ExecutionStatus, stamp: Time | None = None) -> TaskStatus:
    """Return the ``lang2ltl2_msgs/TaskStatus`` of the executor's status."""
    return status_msg(TASK_STATES[status.state], status.ltl, status.current_waypoint,
                      list(status.visited), status.automaton_state, status.progress,
                      status.message, stamp=stamp, command=status.command,
                      sequence=status.sequence)


def pose_to_msg(x: float, y: float, stamp: Time | None = None,
                frame_id: str = "map") -> PoseStamped:
    """Return the ``geometry_msgs/PoseStamped`` of a base position (no rotation)."""
    pose = PoseStamped()
    if stamp is not None:
        pose.header.stamp = stamp
    pose.header.frame_id = frame_id
    pose.pose.position.x, pose.pose.position.y = float(x), float(y)
    pose.pose.orientation.w = 1.0
    return pose


def navigation_feedback_to_msg(event: NavigationFeedback) -> NavigateTo.Feedback:
    """Return the ``NavigateTo`` feedback of an executor's NavigationFeedback event."""
    return NavigateTo.Feedback(current_waypoint=event.waypoint,
                               distance_remaining=float(event.distance_remaining))
