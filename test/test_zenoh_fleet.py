"""Integration tier: two robots, one grounding server, joined only through zenoh on loopback.

The grounding graph (map_server, srer, lt, reg, spg, grounding and a zenoh_bridge listening on
tcp/127.0.0.1:PORT) runs in this run's ROS domain, started by `launch_graph.py --zenoh-listen`
as `make up ZENOH_LISTEN=...` does. Two robot graphs (map_server, planner, sim_base and a bridge
with config/zenoh_robot.yaml, connecting to PORT) run under /robot1 and /robot2, each in a ROS
domain of its own, so DDS cannot join them: only zenoh does. A command put on
lang2ltl2/robot1/nl_command is grounded by the server, planned and walked by robot 1, and robot
2 publishes nothing. Every payload seen is decoded with rosbags (CDR, as rosbag2 stores it).
Also: `lang2ltl2 ground --zenoh` prints the local `lang2ltl2 ground --json` answer.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from graph_fixture import ROOT, start_graph, stop_graph
from lang2ltl2_ltl.spot_adapter import are_equivalent

pytestmark = pytest.mark.integration

sys.path.insert(0, str(ROOT / "ros2_ws" / "src" / "lang2ltl2_zenoh" / "test"))
import launch_graph  # noqa: E402
from zenoh_support import endpoint, free_port, wait_for  # noqa: E402

COMMAND = "go to Panera Bread and then the supermarket"
ROBOT_NODES = ("map_server", "planner", "sim_base")
DOMAIN = int(os.environ["ROS_DOMAIN_ID"])
ROBOT_DOMAINS = {"robot1": DOMAIN + 100, "robot2": DOMAIN + 130}


def _robot_processes(name: str, port: int, log_dir: Path) -> list[subprocess.Popen[bytes]]:
    """Start robot ``name``'s graph in its own domain; return its processes."""
    namespace = f"/{name}"
    commands = [node.command for node in launch_graph.node_commands(None, [], namespace)
                if node.name in ROBOT_NODES]
    bridge = launch_graph.zenoh_bridge_command("", endpoint(port), namespace).command
    robot_file = Path(bridge[bridge.index("--params-file") + 1]).with_name("zenoh_robot.yaml")
    commands.append([*bridge, "--params-file", str(robot_file)])
    env = dict(os.environ, ROS_DOMAIN_ID=str(ROBOT_DOMAINS[name]))
    processes = []
    log_dir.mkdir(parents=True, exist_ok=True)
    for index, command in enumerate(commands):
        log = open(log_dir / f"{name}_{index}.log", "wb")  # noqa: SIM115 - closed with the test
        processes.append(subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT,
                                          env=env, preexec_fn=launch_graph._die_with_parent))
    return processes


def _planner_ready(name: str) -> bool:
    """True once robot ``name``'s planner plans on its map (a call of its plan_task)."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(ROBOT_DOMAINS[name]))
    result = subprocess.run(
        ["ros2", "service", "call", f"/{name}/plan_task", "lang2ltl2_msgs/srv/PlanTask",
         "{ltl: 'F panera_bread'}"], capture_output=True, text=True, timeout=60, env=env)
    return "feasible=True" in result.stdout


@pytest.fixture(scope="module")
def fleet(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Any]]:
    from lang2ltl2_zenoh.core.session import SessionSettings, open_session

    port = free_port()
    logs = tmp_path_factory.mktemp("fleet_logs")
    server = start_graph(logs / "server", ["--zenoh-listen", endpoint(port)])
    robots: list[subprocess.Popen[bytes]] = []
    session = None
    try:
        for name in ROBOT_DOMAINS:
            robots += _robot_processes(name, port, logs)
        session = open_session(SessionSettings(mode="client", connect=(endpoint(port),),
                                               exit_on_failure=True))
        seen: list[tuple[str, bytes]] = []
        session.declare_subscriber(
            "lang2ltl2/**", lambda s: seen.append((str(s.key_expr), s.payload.to_bytes())))
        tokens: set[str] = set()
        session.liveliness().declare_subscriber(
            "lang2ltl2/**", lambda s: tokens.add(str(s.key_expr)), history=True)
        assert wait_for(lambda: {"lang2ltl2/robot1/zenoh_bridge",
                                 "lang2ltl2/robot2/zenoh_bridge"} <= tokens, 60.0), tokens
        for name in ROBOT_DOMAINS:
            assert wait_for(lambda name=name: _planner_ready(name), 90.0), _logs(logs)
        yield {"port": port, "session": session, "seen": seen, "server": server, "logs": logs}
    finally:
        if session is not None:
            session.close()
        for process in robots:
            process.terminate()
        for process in robots:
            try:
                process.wait(10)
            except subprocess.TimeoutExpired:
                process.kill()
        assert stop_graph(server) == 0, server.logs()


def _logs(folder: Path) -> str:
    return "\n".join(f"== {path.name}\n{path.read_text(errors='replace')[-2000:]}"
                     for path in sorted(folder.rglob("*.log")))


def _decoded(seen: list[tuple[str, bytes]], key: str, type_name: str) -> list[Any]:
    from lang2ltl2_zenoh.core import cdr

    return [cdr.decode(payload, type_name) for k, payload in list(seen) if k == key]


def test_a_command_to_robot_1_is_planned_and_walked_by_robot_1_alone(fleet) -> None:
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    session, seen = fleet["session"], fleet["seen"]
    seen.clear()
    session.put("lang2ltl2/robot1/nl_command", serialize_message(String(data=COMMAND)))
    grounded_key, plan_key = "lang2ltl2/robot1/grounded_ltl", "lang2ltl2/robot1/plan"
    status_key = "lang2ltl2/robot1/task_status"
    assert wait_for(lambda: _decoded(seen, grounded_key, "lang2ltl2_msgs/msg/GroundedLTL"),
                    60.0), _logs(fleet["logs"])
    (grounded,) = _decoded(seen, grounded_key, "lang2ltl2_msgs/msg/GroundedLTL")
    assert grounded.success, grounded.error
    assert are_equivalent(grounded.ltl, "F(panera_bread & F jiaho_supermarket)")
    assert wait_for(lambda: _decoded(seen, plan_key, "lang2ltl2_msgs/msg/Plan"), 30.0)
    (plan,) = _decoded(seen, plan_key, "lang2ltl2_msgs/msg/Plan")
    assert plan.feasible and plan.command == COMMAND, plan.reason

    def done() -> list[Any]:
        return [s for s in _decoded(seen, status_key, "lang2ltl2_msgs/msg/TaskStatus")
                if s.state in (2, 3)]

    assert wait_for(done, 120.0), _logs(fleet["logs"])
    assert done()[0].state == 2, done()[0].message
    robot2 = sorted({key for key, _ in seen if key.startswith("lang2ltl2/robot2/")})
    assert set(robot2) <= {"lang2ltl2/robot2/task_status"}, f"robot 2 published {robot2}"
    idle = _decoded(seen, "lang2ltl2/robot2/task_status", "lang2ltl2_msgs/msg/TaskStatus")
    assert all(s.state == 0 and s.command != COMMAND for s in idle), [  # IDLE: not moving
        (s.state, s.command) for s in idle]


def test_the_zenoh_client_prints_what_the_local_cli_prints(fleet) -> None:
    def run(*extra: str) -> dict[str, Any]:
        result = subprocess.run(["lang2ltl2", "ground", COMMAND, "--json", *extra],
                                capture_output=True, text=True, timeout=300)
        assert result.returncode == 0, result.stdout + result.stderr
        return json.loads(result.stdout)

    remote = run("--zenoh", endpoint(fleet["port"]))
    local = run()
    local.pop("timings_ms")
    assert remote.pop("timings_ms") == {}
    assert remote == local


def test_the_client_says_clearly_when_no_graph_listens() -> None:
    result = subprocess.run(
        ["lang2ltl2", "ground", COMMAND, "--zenoh", endpoint(free_port())],
        capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "cannot reach a zenoh peer" in result.stderr and "make up ZENOH_LISTEN" in (
        result.stderr)
    time.sleep(0)  # nothing to wait for: the refusal is immediate
