"""Node tests: planner and sim_base in a private rclpy context on this run's own domain."""

from __future__ import annotations

import time
from collections.abc import Callable

import pytest

rclpy = pytest.importorskip("rclpy")

from apmdp_planner.nodes.planner_node import PlannerNode  # noqa: E402
from apmdp_planner.nodes.sim_base_node import MAX_TICK_PERIODS, SimBaseNode  # noqa: E402
from apmdp_support import TEST_DOMAIN_ID, grid_map  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from lang2ltl2_msgs.action import NavigateTo  # noqa: E402
from lang2ltl2_msgs.msg import GroundedLTL, Plan, SemanticMap, TaskStatus  # noqa: E402
from lang2ltl2_msgs.srv import PlanTask, SetEdgeBlocked  # noqa: E402
from lang2ltl2_ros.qos import MAP_QOS, STREAM_QOS  # noqa: E402
from lang2ltl2_ros.spinning import spinning  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
from rclpy.executors import MultiThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from semantic_map.conversions import map_to_msg  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

TIMEOUT_S = 15.0


def wait_for(predicate: Callable[[], bool], timeout: float = TIMEOUT_S) -> bool:
    """Poll a handshake condition (a message arrived, a subscriber matched) until it holds."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


class Probe(Node):
    """The test's own node: publishes the map and commands, records plans and status."""

    def __init__(self, **kwargs) -> None:
        super().__init__("probe", **kwargs)
        self.map_publisher = self.create_publisher(SemanticMap, "semantic_map", MAP_QOS)
        self.grounded_publisher = self.create_publisher(GroundedLTL, "grounded_ltl", STREAM_QOS)
        self.plan_publisher = self.create_publisher(Plan, "plan", STREAM_QOS)
        self.plans: list[Plan] = []
        self.statuses: list[TaskStatus] = []
        self.poses: list[PoseStamped] = []
        self.create_subscription(Plan, "plan", self.plans.append, STREAM_QOS)
        self.create_subscription(TaskStatus, "task_status", self.statuses.append, STREAM_QOS)
        self.create_subscription(PoseStamped, "robot_pose", self.poses.append, STREAM_QOS)
        self.plan_client = self.create_client(PlanTask, "plan_task")
        self.block_client = self.create_client(SetEdgeBlocked, "set_edge_blocked")
        self.stop_client = self.create_client(Trigger, "stop")
        self.navigate_client = ActionClient(self, NavigateTo, "navigate_to")

    def call(self, client, request):
        assert client.wait_for_service(timeout_sec=TIMEOUT_S)
        future = client.call_async(request)
        assert wait_for(future.done)
        return future.result()

    def status_where(self, predicate) -> TaskStatus | None:
        return next((s for s in list(self.statuses) if predicate(s)), None)


@pytest.fixture
def graph_nodes():
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=TEST_DOMAIN_ID)
    planner = PlannerNode(context=context)
    base = SimBaseNode(context=context, parameter_overrides=[
        Parameter("speed_mps", value=50.0), Parameter("start_waypoint", value="i_0_0"),
        Parameter("publish_rate_hz", value=50.0)])
    probe = Probe(context=context)
    executor = MultiThreadedExecutor(num_threads=6, context=context)
    for node in (planner, base, probe):
        executor.add_node(node)
    try:
        with spinning(executor):
            probe.map_publisher.publish(map_to_msg(grid_map(), include_images=False))
            assert wait_for(lambda: planner.has_map and bool(probe.poses))
            assert wait_for(lambda: planner._pose is not None)
            assert wait_for(lambda: probe.grounded_publisher.get_subscription_count() > 0
                            and probe.plan_publisher.get_subscription_count() > 1)
            yield planner, base, probe
    finally:
        for node in (planner, base, probe):
            node.destroy_node()
        rclpy.shutdown(context=context)


def grounded(ltl: str, success: bool = True, error: str = "") -> GroundedLTL:
    return GroundedLTL(command=f"command for {ltl}", success=success, error=error, ltl=ltl)


def test_grounded_ltl_becomes_a_plan_that_the_base_executes(graph_nodes):
    _, _, probe = graph_nodes
    probe.grounded_publisher.publish(grounded("F(cafe & F bank)"))
    assert wait_for(lambda: probe.plans)
    plan = probe.plans[0]
    assert plan.feasible and plan.waypoints[0] == "i_0_0" and plan.waypoints[-1] == "i_2_4"
    assert plan.command == "command for F(cafe & F bank)" and plan.ltl == "F(cafe & F bank)"
    assert plan.cost == pytest.approx(60.0) and not plan.is_lasso
    assert [label.waypoint_id for label in plan.labels] == list(plan.waypoints)
    done = lambda: probe.status_where(lambda s: s.state == TaskStatus.DONE)  # noqa: E731
    assert wait_for(lambda: done() is not None)
    assert list(done().visited) == list(plan.waypoints)
    assert done().progress == "satisfied" and done().current_waypoint == "i_2_4"


def test_failed_grounding_is_answered_with_a_refusal_and_the_base_stays(graph_nodes):
    _, _, probe = graph_nodes
    probe.grounded_publisher.publish(grounded("", success=False, error="no landmark 'zoo'"))
    assert wait_for(lambda: probe.plans)
    assert not probe.plans[0].feasible and "no landmark 'zoo'" in probe.plans[0].reason
    assert wait_for(lambda: probe.status_where(lambda s: s.state == TaskStatus.ABORTED))
    aborted = probe.status_where(lambda s: s.state == TaskStatus.ABORTED)
    assert "no landmark 'zoo'" in aborted.message and aborted.current_waypoint == "i_0_0"


def test_infeasible_formula_is_refused_before_motion(graph_nodes):
    _, base, probe = graph_nodes
    probe.grounded_publisher.publish(grounded("F cafe & G !cafe"))
    assert wait_for(lambda: probe.plans)
    assert not probe.plans[0].feasible and "contradict" in probe.plans[0].reason
    assert wait_for(lambda: probe.status_where(lambda s: s.state == TaskStatus.ABORTED))
    assert base._at == "i_0_0" and not base._route


def test_plan_task_service(graph_nodes):
    _, _, probe = graph_nodes
    response = probe.call(probe.plan_client, PlanTask.Request(ltl="F museum", start_waypoint=""))
    assert response.plan.feasible and response.plan.waypoints[-1] == "i_2_0"
    response = probe.call(probe.plan_client, PlanTask.Request(ltl="F lm_x", start_waypoint=""))
    assert not response.plan.feasible and "'lm_x' is not a landmark" in response.plan.reason


def test_blocking_an_edge_mid_run_triggers_a_replan(graph_nodes):
    _, base, probe = graph_nodes
    probe.grounded_publisher.publish(grounded("F(cafe & F bank)"))
    assert wait_for(lambda: probe.plans and probe.status_where(
        lambda s: s.state == TaskStatus.RUNNING))
    plan = probe.plans[0]
    last_edge = plan.waypoints[-2], plan.waypoints[-1]  # i_1_4 - i_2_4 on the way to the bank
    response = probe.call(probe.block_client, SetEdgeBlocked.Request(
        from_id=last_edge[0], to_id=last_edge[1], blocked=True))
    assert response.success, response.message
    done = lambda: probe.status_where(lambda s: s.state == TaskStatus.DONE)  # noqa: E731
    assert wait_for(lambda: done() is not None)
    walk = list(done().visited)
    used = {frozenset(pair) for pair in zip(walk, walk[1:], strict=False)}
    assert frozenset(last_edge) not in used and walk[-1] == "i_2_4"
    assert base.replan_count >= 1
    assert probe.status_where(lambda s: "replanned" in s.message) is not None


def test_lasso_runs_until_stopped_then_a_new_plan_runs(graph_nodes):
    _, base, probe = graph_nodes
    probe.grounded_publisher.publish(grounded("G F cafe & G F museum"))
    assert wait_for(lambda: probe.plans)
    assert probe.plans[0].is_lasso
    cycle_length = len(probe.plans[0].cycle)
    # A walk of 13 edges, 2.6 s at 50 m/s. The base's timer fires 7-14 times a second under
    # this executor instead of 50; the base moves by the time that passed, so the walk still
    # takes about 2.6 s, but a tick can lag up to MAX_TICK_PERIODS: a wide margin.
    assert wait_for(lambda: len(base._visited) > len(probe.plans[0].waypoints) + cycle_length,
                    timeout=4 * TIMEOUT_S)
    assert probe.status_where(lambda s: s.state == TaskStatus.DONE) is None
    response = probe.call(probe.stop_client, Trigger.Request())
    assert response.success
    assert wait_for(lambda: not base._route)
    assert wait_for(lambda: probe.status_where(lambda s: s.state == TaskStatus.IDLE
                                               and "stopped" in s.message))
    assert probe.status_where(lambda s: s.state == TaskStatus.DONE) is None
    # A new plan after the stop runs from where the base is.
    here = base._at
    probe.grounded_publisher.publish(grounded("F bank"))
    assert wait_for(lambda: probe.status_where(lambda s: s.state == TaskStatus.DONE))
    done = probe.status_where(lambda s: s.state == TaskStatus.DONE)
    assert done.visited[0] == here and done.current_waypoint == "i_2_4"


def test_the_base_moves_by_the_time_that_passed_not_by_ticks(graph_nodes, monkeypatch):
    _, base, _ = graph_nodes
    clock = iter([100.0, 100.1, 100.1, 107.0])
    monkeypatch.setattr("apmdp_planner.nodes.sim_base_node.time.monotonic",
                        lambda: next(clock))
    base._last_tick_s = None
    assert base._elapsed_s() == pytest.approx(0.02)  # the first tick: one period (50 Hz)
    assert base._elapsed_s() == pytest.approx(0.1)  # a late tick: five periods' worth
    assert base._elapsed_s() == 0.0
    # after a stall the base resumes, at most MAX_TICK_PERIODS periods at once
    assert base._elapsed_s() == pytest.approx(MAX_TICK_PERIODS * 0.02)


def test_navigate_to_action(graph_nodes):
    _, _, probe = graph_nodes
    assert probe.navigate_client.wait_for_server(timeout_sec=TIMEOUT_S)
    feedback: list[str] = []
    goal_future = probe.navigate_client.send_goal_async(
        NavigateTo.Goal(waypoint_id="i_2_4"),
        feedback_callback=lambda message: feedback.append(message.feedback.current_waypoint))
    assert wait_for(goal_future.done)
    result_future = goal_future.result().get_result_async()
    assert wait_for(result_future.done)
    result = result_future.result().result
    assert result.success, result.message
    assert feedback and feedback[-1] == "i_2_4"


def test_a_new_plan_preempts_the_running_one(graph_nodes):
    _, base, probe = graph_nodes
    probe.grounded_publisher.publish(grounded("G F cafe & G F museum"))
    assert wait_for(lambda: probe.status_where(lambda s: s.state == TaskStatus.RUNNING))
    probe.grounded_publisher.publish(grounded("F bank"))
    assert wait_for(lambda: probe.status_where(lambda s: s.state == TaskStatus.DONE))
    done = probe.status_where(lambda s: s.state == TaskStatus.DONE)
    assert done.current_waypoint == "i_2_4" and done.progress == "satisfied"
    assert done.ltl == "F bank"


def test_every_pattern_over_the_bundled_map_gets_a_plan_or_a_refusal(graph_nodes):
    from apmdp_planner.core.graph import WaypointGraph
    from apmdp_support import BOSTON, PATTERNS, ground, replay
    from semantic_map.core.storage import load_map

    if not BOSTON.exists():
        pytest.skip("bundled boston map not built")
    planner, _, probe = graph_nodes
    semantic_map = load_map(BOSTON, check_images=False)
    probe.map_publisher.publish(map_to_msg(semantic_map, include_images=False))
    assert wait_for(lambda: planner._graph is not None and len(planner._graph.ids) ==
                    len(semantic_map.waypoints))
    graph = WaypointGraph.from_semantic_map(semantic_map)
    landmark_ids = sorted(semantic_map.landmarks)[-5:]
    formulas = [ground(lifted, landmark_ids) for _, _, lifted in PATTERNS]
    for count, formula in enumerate(formulas, start=1):  # one at a time: depth-10 queues
        probe.grounded_publisher.publish(grounded(formula))
        assert wait_for(lambda count=count: len(probe.plans) == count), formula
    for formula, plan in zip(formulas, probe.plans, strict=True):
        assert plan.ltl == formula
        if plan.feasible:
            assert replay(formula, graph, list(plan.waypoints), list(plan.cycle)), formula
        else:
            assert plan.reason, formula


def test_blocking_every_route_mid_run_aborts_with_the_reason(graph_nodes):
    _, base, probe = graph_nodes
    probe.grounded_publisher.publish(grounded("F bank"))
    assert wait_for(lambda: probe.status_where(lambda s: s.state == TaskStatus.RUNNING))
    for a, b in (("i_1_4", "i_2_4"), ("i_2_3", "i_2_4")):  # every edge into the bank
        response = probe.call(probe.block_client, SetEdgeBlocked.Request(
            from_id=a, to_id=b, blocked=True))
        assert response.success, response.message
    aborted = lambda: probe.status_where(lambda s: s.state == TaskStatus.ABORTED)  # noqa: E731
    assert wait_for(lambda: aborted() is not None)
    assert "blocked" in aborted().message and "'bank'" in aborted().message
    assert base._at != "i_2_4" and not base._route
    response = probe.call(probe.block_client, SetEdgeBlocked.Request(
        from_id="i_0_0", to_id="i_2_4", blocked=True))
    assert not response.success and "no edge" in response.message
