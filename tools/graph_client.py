"""A client of the running graph for tests and tools: records topics, with a handshake.

TopicRecorder runs a private rclpy context in a thread and collects the messages of the given
topics; its handshake() proves that every recorded topic is matched end to end before a
command is sent (discovery matches each publisher/subscription pair on its own).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import Any


@dataclass
class TopicRecorder:
    """A private rclpy context with subscriptions that collect messages, spun in a thread."""

    topics: dict[str, Any]
    received: dict[str, list[Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        import rclpy
        from lang2ltl2_ros.qos import STREAM_QOS
        from lang2ltl2_ros.spinning import spinning
        from rclpy.executors import SingleThreadedExecutor

        self._context = rclpy.Context()
        rclpy.init(context=self._context)
        self.node = rclpy.create_node("integration_test_recorder", context=self._context)
        self._lock = threading.Lock()
        for topic, message_type in self.topics.items():
            self.received[topic] = []
            self.node.create_subscription(
                message_type, topic, lambda m, t=topic: self._store(t, m), STREAM_QOS)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)
        self._spinning = spinning(self._executor)
        self._spinning.__enter__()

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

    def handshake(self, timeout_s: float = 60.0, command_topic: str = "/nl_command") -> None:
        """Make sure every recorded topic delivers to us before a test publishes commands.

        Discovery matches each publisher/subscription pair on its own, so seeing one topic's
        publisher says nothing of another's. This publishes an empty command (which the graph
        answers with a refusal on /grounded_ltl and on /plan) until the answer has arrived on
        every recorded topic, then forgets the probe's messages. ``command_topic`` is the
        graph's command topic (``/spot1/nl_command`` for a graph under ``/spot1``).
        """
        from lang2ltl2_ros.qos import STREAM_QOS
        from std_msgs.msg import String

        publisher = self.node.create_publisher(String, command_topic, STREAM_QOS)
        answered = [t for t in self.received if t.endswith(("/grounded_ltl", "/plan"))]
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

        self._spinning.__exit__(None, None, None)  # loop joined, then the executor shut down
        self.node.destroy_node()
        rclpy.try_shutdown(context=self._context)
