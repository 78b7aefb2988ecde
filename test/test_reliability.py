"""Integration tier: the graph under load and under faults (issue 24).

- Load: 8 concurrent /ground_command clients (bench/soak_ros.py with a small count): every
  call answered, the latency percentiles printed.
- Faults: each node of the graph is SIGKILLed in turn while commands stream on /nl_command;
  the launcher restarts it and the graph is READY again within RECOVERY_TARGET_S, and every
  command the grounding node took is answered on /grounded_ltl (a result or a failure) within
  ANSWER_BOUND_S of that. The only commands allowed to go unanswered are those in flight inside
  the grounding node when that very process is killed.

These run after the other integration tests (file order): they restart nodes of the shared
graph, which is READY again when they finish.
"""

from __future__ import annotations

import os
import re
import signal
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import process_check
import pytest
import yaml
from graph_fixture import ROOT, RunningGraph, TopicRecorder, recorder

pytestmark = pytest.mark.integration

sys.path.insert(0, str(ROOT / "bench"))
GRAPH_FILE = ROOT / "ros2_ws" / "src" / "lang2ltl2_grounding" / "config" / "graph.yaml"
#: The issue's target: the graph is READY again within 15 s of a node's death.
RECOVERY_TARGET_S = 15.0
#: How long the graph may take to be READY again after a kill before the test fails.
ANSWER_TIMEOUT_S = 60.0
#: Every command is answered within this of the graph being READY again (or of being sent,
#: if later). Almost every answer comes within seconds (a request lost with a killed module
#: node is sent again to its respawned server); one whose resends were lost too (seen once
#: in a fresh clone's CI, after lt's kill) fails at the grounding node's service_timeout_s
#: (30 s): a bounded error, never a hang.
ANSWER_BOUND_S = 45.0
COMMAND_PERIOD_S = 0.25
LEASE_S = 4.0
SOAK_CLIENTS, SOAK_CALLS = 8, 25
#: How the grounding node logs each answer it gives (a result or a refusal).
ANSWER_LOG_LINE = re.compile(r"\]: (?:grounded|cannot ground|internal error grounding) ")


@pytest.fixture(scope="module")
def answers(graph: RunningGraph) -> Iterator[TopicRecorder]:
    from lang2ltl2_msgs.msg import GroundedLTL

    yield from recorder({"/grounded_ltl": GroundedLTL})


def test_eight_clients_every_call_answered(graph: RunningGraph) -> None:
    from soak_ros import soak

    grounding_log = graph.log_dir / "grounding.log"
    log_start = grounding_log.stat().st_size if grounding_log.exists() else 0
    result = soak(SOAK_CLIENTS, SOAK_CALLS, call_timeout_s=ANSWER_TIMEOUT_S)
    print(f"\nsoak {SOAK_CLIENTS} x {SOAK_CALLS}: {result.report()}")
    assert result.calls == SOAK_CLIENTS * SOAK_CALLS
    # Rare (2 of 200 once in a fresh clone, not reproduced in 5,600 soak calls since): the
    # grounding node's count of answers tells a response lost on the way back from a request
    # that never reached it (each answer is one "grounded", "cannot ground" or "internal
    # error grounding" line).
    log = grounding_log.read_bytes()[log_start:].decode(errors="replace")
    answered_by_node = len(ANSWER_LOG_LINE.findall(log))
    assert not result.lost, (
        f"lost {len(result.lost)}: {result.lost[:5]}; the grounding node answered "
        f"{answered_by_node} calls (warm-up included) of the soak's "
        f"{result.calls + SOAK_CLIENTS + result.warm_up_resends}\n{graph.logs()}")
    assert len(result.latencies_ms) == result.calls


def _node_names() -> list[str]:
    return [entry["name"] for entry in yaml.safe_load(GRAPH_FILE.read_text())["nodes"]]


def _node_pid(graph: RunningGraph, name: str) -> int:
    for pid in process_check.children_of(graph.launcher.pid):
        try:
            arguments = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if f"__node:={name}".encode() in arguments and process_check.is_running(pid):
            return pid
    raise AssertionError(f"no running process of node {name}\n{graph.logs()}")


class CommandStream:
    """Publishes a numbered command on /nl_command every period while a subscriber exists."""

    def __init__(self, rec: TopicRecorder, tag: str) -> None:
        from lang2ltl2_ros.qos import STREAM_QOS
        from std_msgs.msg import String

        self._string = String
        self._publisher = rec.node.create_publisher(String, "/nl_command", STREAM_QOS)
        self._tag = tag
        self.sent: list[tuple[float, str]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(COMMAND_PERIOD_S):
            if self._publisher.get_subscription_count() == 0:
                continue  # the grounding node is down: nobody would take the command
            text = f"go to Panera Bread ({self._tag} {len(self.sent)})"
            self.sent.append((time.monotonic(), text))
            self._publisher.publish(self._string(data=text))

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)


def test_every_node_killed_under_load_recovers_with_no_lost_command(
        graph: RunningGraph, answers: TopicRecorder) -> None:
    recoveries: dict[str, float] = {}
    for name in _node_names():
        ready_before = sum(line.startswith("READY again") for line in graph.later_lines)
        stream = CommandStream(answers, name)
        try:
            time.sleep(1.0)  # commands are streaming
            pid = _node_pid(graph, name)
            killed_at = time.monotonic()
            os.kill(pid, signal.SIGKILL)
            deadline = killed_at + ANSWER_TIMEOUT_S
            while sum(line.startswith("READY again")
                      for line in graph.later_lines) == ready_before:
                assert time.monotonic() < deadline, (
                    f"the graph was not READY again {ANSWER_TIMEOUT_S:.0f} s after {name} was "
                    f"killed: {graph.later_lines[-5:]}\n{graph.logs()}")
                assert graph.launcher.poll() is None, f"the launcher exited\n{graph.logs()}"
                time.sleep(0.1)
            recoveries[name] = time.monotonic() - killed_at
            time.sleep(1.0)  # commands stream on the recovered graph
        finally:
            stream.stop()
        # Every command taken is answered (a plan-ready result, a refusal, a failure naming
        # the dead node, or superseded by a newer one) within ANSWER_BOUND_S of the graph
        # being READY again; none hangs. A request lost with a killed module node is sent
        # again to its respawned server (ModuleService), seldom left to service_timeout_s.
        # Commands inside a killed grounding process die with it, and so do those sent to it
        # before discovery drops it (lease: 4 s, config/fastdds_loopback.xml): those may go
        # unanswered, and are only looked for once the others are in.
        recovered_at = killed_at + recoveries[name]
        may_be_lost = [(sent_at, text) for sent_at, text in stream.sent
                       if name == "grounding" and -1.0 < sent_at - killed_at < LEASE_S + 1.0]
        lost = []
        for sent_at, text in stream.sent:
            if (sent_at, text) in may_be_lost:
                continue
            bound = max(recovered_at, sent_at) + ANSWER_BOUND_S
            try:
                answers.wait_for("/grounded_ltl", lambda m, t=text: m.command == t,
                                 max(0.5, bound - time.monotonic()))
            except TimeoutError:
                lost.append((round(sent_at - killed_at, 2), text))
        assert not lost, (name, lost, graph.logs())
        died_with_it = 0
        for _, text in may_be_lost:
            try:
                answers.wait_for("/grounded_ltl", lambda m, t=text: m.command == t, 0.5)
            except TimeoutError:
                died_with_it += 1
        if name == "grounding":
            print(f"\n{died_with_it} of {len(may_be_lost)} commands sent within the "
                  "grounding process's last lease died with it")
    print("\nREADY again after SIGKILL (s): "
          + ", ".join(f"{name} {seconds:.1f}" for name, seconds in recoveries.items()))
    slow = {name: round(s, 1) for name, s in recoveries.items() if s > RECOVERY_TARGET_S}
    assert not slow, f"recovery above {RECOVERY_TARGET_S:.0f} s: {slow}"
