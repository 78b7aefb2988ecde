"""One short-lived rclpy node per command, QoS choices, and graph waits shared by the verbs."""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from ros2_cli.errors import CliError

RELIABILITY_CHOICES = ('system_default', 'reliable', 'best_effort')
DURABILITY_CHOICES = ('system_default', 'transient_local', 'volatile')
HISTORY_CHOICES = ('system_default', 'keep_last', 'keep_all')
#: How long list/type lookups let discovery run, in seconds (ros2cli's --spin-time). Without
#: ros2cli's daemon every command discovers the graph anew; on this machine a participant is
#: sometimes seen only after ~2 s, so the lists wait this long.
DEFAULT_SPIN_TIME = 2.5


class StopFlag:
    """Set by SIGINT/SIGTERM so loops end cleanly instead of dying mid-write."""

    def __init__(self) -> None:
        self.stopped = False
        self.signal_name = ''

    def install(self) -> None:
        """Route SIGINT and SIGTERM to this flag."""
        for each in (signal.SIGINT, signal.SIGTERM):
            signal.signal(each, self._handle)

    def _handle(self, number: int, _frame: Any) -> None:
        self.stopped = True
        self.signal_name = signal.Signals(number).name

    def __bool__(self) -> bool:
        return self.stopped


def _check_network_rule() -> None:
    range_value = os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', '')
    if range_value != 'LOCALHOST':
        raise CliError(
            'ROS_AUTOMATIC_DISCOVERY_RANGE must be LOCALHOST on this network (it is '
            f"'{range_value or 'unset'}'); run 'source env.sh' at the repository root"
        )
    profile = os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE', '')
    if not profile or not os.path.isfile(profile):
        raise CliError(
            'FASTRTPS_DEFAULT_PROFILES_FILE must name the loopback-only Fast DDS profile '
            f"(it is '{profile or 'unset'}'); run 'source env.sh' at the repository root"
        )


#: The process-wide stop request: set by SIGINT/SIGTERM, checked by every wait loop.
STOP = StopFlag()


def stopped(node: Any | None = None) -> bool:
    """Return True once SIGINT/SIGTERM arrived (or the node's context went away)."""
    return bool(STOP) or (node is not None and not node.context.ok())


@contextmanager
def ros_node(verb: str) -> Iterator[Any]:
    """Start rclpy with a hidden node ``_ros2cli_<verb>_<pid>`` and tear everything down after.

    SIGINT/SIGTERM set ``STOP`` instead of rclpy's handlers shutting the context under a running
    wait, so every verb winds down cleanly (a bag being recorded is closed properly).
    """
    _check_network_rule()
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    context = rclpy.Context()
    rclpy.init(args=[], context=context, signal_handler_options=SignalHandlerOptions.NO)
    STOP.install()
    node = rclpy.create_node(f'_ros2cli_{verb}_{os.getpid()}', context=context,
                             start_parameter_services=False,
                             enable_rosout=False)
    try:
        yield node
    finally:
        try:
            node.destroy_node()
        finally:
            rclpy.try_shutdown(context=context)


def spin_for(node: Any, seconds: float, until: Callable[[], bool] | None = None) -> bool:
    """Spin ``node`` up to ``seconds`` (forever when negative); True as soon as ``until()`` is."""
    import rclpy

    executor = rclpy.executors.SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    deadline = None if seconds < 0 else time.monotonic() + seconds
    try:
        while True:
            if until is not None and until():
                return True
            if stopped(node):
                return False
            remaining = 0.05 if deadline is None else deadline - time.monotonic()
            if remaining <= 0:
                return until is not None and until()
            try:
                executor.spin_once(timeout_sec=min(0.05, remaining))
            except rclpy.executors.ExternalShutdownException:
                return False  # SIGINT/SIGTERM through rclpy's handlers: the caller winds down
    finally:
        executor.remove_node(node)
        executor.shutdown(timeout_sec=0)


def settle_graph(node: Any, query: Callable[[], Any], spin_time: float,
                 minimum: float | None = None, stable_for: float = 0.3) -> Any:
    """Return ``query()`` after ``minimum`` s (default: all of spin_time) once it held still.

    Without ros2cli's daemon every command discovers the graph anew; this waits for it.
    """
    if minimum is None:
        minimum = spin_time
    start = time.monotonic()
    last = query()
    last_change = start
    while True:
        now = time.monotonic()
        if now - start >= spin_time:
            return last
        if now - start >= minimum and now - last_change >= stable_for:
            return last
        time.sleep(0.05)
        current = query()
        if current != last:
            last = current
            last_change = time.monotonic()


def make_qos(reliability: str | None = None, durability: str | None = None,
             depth: int = 10, history: str | None = None) -> Any:
    """Return a QoSProfile from ros2cli-style choice names (None means ros2's default)."""
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        QoSProfile,
        ReliabilityPolicy,
    )

    profile = QoSProfile(depth=depth)
    if reliability:
        profile.reliability = {
            'system_default': ReliabilityPolicy.SYSTEM_DEFAULT,
            'reliable': ReliabilityPolicy.RELIABLE,
            'best_effort': ReliabilityPolicy.BEST_EFFORT,
        }[reliability]
    if durability:
        profile.durability = {
            'system_default': DurabilityPolicy.SYSTEM_DEFAULT,
            'transient_local': DurabilityPolicy.TRANSIENT_LOCAL,
            'volatile': DurabilityPolicy.VOLATILE,
        }[durability]
    if history:
        profile.history = {
            'system_default': HistoryPolicy.SYSTEM_DEFAULT,
            'keep_last': HistoryPolicy.KEEP_LAST,
            'keep_all': HistoryPolicy.KEEP_ALL,
        }[history]
    return profile


def adapted_subscription_qos(node: Any, topic: str, reliability: str | None,
                             durability: str | None, depth: int = 10) -> Any:
    """QoS that matches every publisher of ``topic`` and gets latched samples where offered.

    Transient local only if all publishers offer it (a transient local reader cannot match a
    volatile writer); reliable only if all publishers are reliable; user choices win.
    """
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    publishers = node.get_publishers_info_by_topic(topic)
    if reliability is None:
        if publishers and all(info.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                              for info in publishers):
            reliability = 'reliable'
        elif publishers:
            reliability = 'best_effort'
        else:
            reliability = 'reliable'
    if durability is None:
        if publishers and all(info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                              for info in publishers):
            durability = 'transient_local'
        else:
            durability = 'volatile'
    return make_qos(reliability, durability, depth)


def qos_key(profile: Any) -> tuple[int, int]:
    """Return what decides whether a subscription matches: (reliability, durability)."""
    return int(profile.reliability), int(profile.durability)


def topic_types(node: Any, topic: str) -> list[str]:
    """Types the graph knows for ``topic`` (empty if it is not in the graph)."""
    for name, types in node.get_topic_names_and_types():
        if name == topic:
            return list(types)
    return []


def expand_topic_name(node: Any, topic: str) -> str:
    """Resolve a relative name the way rclpy would for this node (``chatter`` -> /chatter)."""
    return node.resolve_topic_name(topic) if not topic.startswith('/') else topic
