"""Start the real node graph (separate processes) for integration tests, and a test client."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
READY_TIMEOUT_S = 240.0


@dataclass
class RunningGraph:
    """The launcher process of a running graph and where its nodes log."""

    launcher: subprocess.Popen[str]
    log_dir: Path
    ready_line: str

    def logs(self) -> str:
        """Return every node's log, for failure messages."""
        return "\n".join(
            f"== {path.name}\n{path.read_text(errors='replace')[-3000:]}"
            for path in sorted(self.log_dir.glob("*.log")))


def start_graph(log_dir: Path, extra_args: list[str] | None = None) -> RunningGraph:
    """Start tools/launch_graph.py and wait for READY; raise with the logs if it fails."""
    launcher = subprocess.Popen(
        [sys.executable, str(ROOT / "tools" / "launch_graph.py"), "--log-dir", str(log_dir),
         "--ready-timeout", str(READY_TIMEOUT_S), *(extra_args or [])],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=dict(os.environ))
    assert launcher.stdout is not None
    lines: list[str] = []
    for line in launcher.stdout:
        lines.append(line)
        if line.startswith("READY"):
            graph = RunningGraph(launcher, log_dir, line.strip())
            threading.Thread(target=_drain, args=(launcher,), daemon=True).start()
            return graph
    launcher.wait()
    logs = RunningGraph(launcher, log_dir, "").logs()
    raise RuntimeError(f"graph did not start: {''.join(lines)}\n{logs}")


def _drain(launcher: subprocess.Popen[str]) -> None:
    assert launcher.stdout is not None
    for _ in launcher.stdout:
        pass


def stop_graph(graph: RunningGraph, timeout_s: float = 30.0) -> int:
    """Ctrl-C the launcher as a user would; return its exit code."""
    graph.launcher.send_signal(signal.SIGINT)
    return graph.launcher.wait(timeout=timeout_s)


def ros2(*args: str, timeout_s: float = 60.0) -> subprocess.CompletedProcess[str]:
    """Run the `ros2` command line as a user would type it (ours or a real install's)."""
    return subprocess.run(["ros2", *args], capture_output=True, text=True, timeout=timeout_s,
                          env=dict(os.environ))


@dataclass
class TopicRecorder:
    """A private rclpy context with subscriptions that collect messages, spun in a thread."""

    topics: dict[str, Any]
    received: dict[str, list[Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        import rclpy
        from lang2ltl2_grounding.qos import COMMAND_QOS
        from rclpy.executors import SingleThreadedExecutor

        self._context = rclpy.Context()
        rclpy.init(context=self._context)
        self.node = rclpy.create_node("integration_test_recorder", context=self._context)
        self._lock = threading.Lock()
        for topic, message_type in self.topics.items():
            self.received[topic] = []
            self.node.create_subscription(
                message_type, topic, lambda m, t=topic: self._store(t, m), COMMAND_QOS)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while self._context.ok():
            try:
                self._executor.spin_once(timeout_sec=0.1)
            except Exception:  # noqa: BLE001 - shutting down
                return

    def _store(self, topic: str, message: Any) -> None:
        with self._lock:
            self.received[topic].append(message)

    def wait_for(self, topic: str, predicate: Any, timeout_s: float = 60.0) -> Any:
        """Return the first message on topic satisfying predicate, or raise TimeoutError."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            with self._lock:
                for message in self.received[topic]:
                    if predicate(message):
                        return message
            time.sleep(0.05)
        raise TimeoutError(f"no matching message on {topic} within {timeout_s} s")

    def handshake(self, timeout_s: float = 60.0) -> None:
        """Make sure every recorded topic delivers to us before a test publishes commands.

        Discovery matches each publisher/subscription pair on its own, so seeing one topic's
        publisher says nothing of another's. This publishes an empty command (which the graph
        answers with a refusal on /grounded_ltl and on /plan) until the answer has arrived on
        every recorded topic, then forgets the probe's messages.
        """
        from lang2ltl2_grounding.qos import COMMAND_QOS
        from std_msgs.msg import String

        publisher = self.node.create_publisher(String, "/nl_command", COMMAND_QOS)
        answered = [t for t in ("/grounded_ltl", "/plan") if t in self.received]
        deadline = time.monotonic() + timeout_s
        try:
            while time.monotonic() < deadline:
                if publisher.get_subscription_count() > 0:
                    publisher.publish(String(data=""))
                    probe_deadline = time.monotonic() + 2.0
                    while time.monotonic() < probe_deadline:
                        with self._lock:
                            if all(any(m.command == "" for m in self.received[t])
                                   for t in answered):
                                for topic in answered:
                                    self.received[topic] = [
                                        m for m in self.received[topic] if m.command != ""]
                                return
                        time.sleep(0.05)
                else:
                    time.sleep(0.05)
            raise TimeoutError(f"no answer to the probe command on {answered} in {timeout_s} s")
        finally:
            self.node.destroy_publisher(publisher)

    def close(self) -> None:
        """Shut the private context down."""
        import rclpy

        self._executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self._context)
        self._thread.join(timeout=5)


def recorder(topics: dict[str, Any]) -> Iterator[TopicRecorder]:
    """Yield a TopicRecorder, matched to the graph (handshake), and close it afterwards."""
    rec = TopicRecorder(topics)
    try:
        rec.handshake()
        yield rec
    finally:
        rec.close()
