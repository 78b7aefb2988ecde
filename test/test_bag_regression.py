"""Integration tier: replay the recorded regression bag through the running graph.

The bag in bags/grounding_regression was recorded by the project's own `ros2 bag record`
(tools/record_regression_bag.py). Its /nl_command messages are replayed with `ros2 bag play`
into the live graph, and the decoded /grounded_ltl and /plan outputs must match the recorded
ones: same success and error, equivalent lifted and grounded formulas (Spot), the same
landmark per symbol, the same feasibility and the same landmarks visited in the same order.

Where the live graph planned from another start than the recording did (a lasso keeps the base
walking its cycle, so where the next command finds the robot depends on timing), the recorded
formula is planned again from the recorded start through /plan_task, and that plan is compared.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from bag_decode import read_bag
from graph_fixture import RunningGraph, TopicRecorder, recorder, ros2
from lang2ltl2_ltl.spot_adapter import are_equivalent

pytestmark = pytest.mark.integration

BAG = Path(__file__).resolve().parents[1] / "bags" / "grounding_regression"


@pytest.fixture(scope="module")
def recorded() -> dict[str, list]:
    messages = read_bag(BAG)
    by_topic: dict[str, list] = {}
    for topic, _, message in messages:
        by_topic.setdefault(topic, []).append(message)
    return by_topic


@pytest.fixture(scope="module")
def live(graph: RunningGraph) -> Iterator[TopicRecorder]:
    from lang2ltl2_msgs.msg import GroundedLTL, Plan

    yield from recorder({"/grounded_ltl": GroundedLTL, "/plan": Plan})


def test_bag_has_inputs_and_outputs(recorded: dict[str, list]) -> None:
    assert len(recorded["/nl_command"]) >= 5
    assert len(recorded["/grounded_ltl"]) == len(recorded["/nl_command"])
    assert {m.data for m in recorded["/nl_command"]} == {
        m.command for m in recorded["/grounded_ltl"]}


def test_replay_reproduces_recorded_outputs(
        recorded: dict[str, list], live: TopicRecorder) -> None:
    result = ros2("bag", "play", str(BAG), "--topics", "/nl_command", "--wait-for-subscribers",
                  timeout_s=120)
    assert result.returncode == 0, result.stdout + result.stderr
    for old in recorded["/grounded_ltl"]:
        new = live.wait_for("/grounded_ltl", lambda m, c=old.command: m.command == c, 120)
        assert new.success == old.success, (old.command, new.error)
        assert new.error == old.error, old.command
        if not old.success:
            continue
        assert are_equivalent(new.lifted_ltl, old.lifted_ltl), old.command
        assert are_equivalent(new.ltl, old.ltl), old.command
        assert [(g.symbol, g.landmark_id) for g in new.groundings] == [
            (g.symbol, g.landmark_id) for g in old.groundings], old.command
    for old in recorded["/plan"]:
        new = live.wait_for("/plan", lambda m, c=old.command: m.command == c, 120)
        if old.feasible and list(new.waypoints[:1]) != list(old.waypoints[:1]):
            new = plan_from(live, old.ltl, old.waypoints[0])
        assert new.feasible == old.feasible, (old.command, new.reason)
        assert landmark_visits(new) == landmark_visits(old), old.command
        assert new.is_lasso == old.is_lasso, old.command


def plan_from(live: TopicRecorder, ltl: str, start_waypoint: str, timeout_s: float = 60.0):
    """The live planner's plan for ``ltl`` from ``start_waypoint`` (a /plan_task call)."""
    from lang2ltl2_msgs.srv import PlanTask

    client = live.node.create_client(PlanTask, "/plan_task")
    try:
        assert client.wait_for_service(timeout_sec=timeout_s), "no /plan_task service"
        future = client.call_async(PlanTask.Request(ltl=ltl, start_waypoint=start_waypoint))
        deadline = time.monotonic() + timeout_s
        while not future.done():
            assert time.monotonic() < deadline, f"/plan_task gave no answer in {timeout_s} s"
            time.sleep(0.05)
        return future.result().plan
    finally:
        live.node.destroy_client(client)


def landmark_visits(plan) -> list[list[str]]:
    """The landmarks a plan passes, in order, after its start waypoint.

    The start depends on where earlier commands left the simulated base, so plans are
    compared by what they visit, not by the street waypoints between.
    """
    return [list(label.propositions) for label in plan.labels[1:] if label.propositions]
