"""lang2ltl2_ros.spinning: the spin loop runs callbacks, then stops and joins before shutdown."""

from __future__ import annotations

import gc
import threading
import time

import pytest

rclpy = pytest.importorskip("rclpy")

from lang2ltl2_ros.spinning import SpinThreadError, spinning  # noqa: E402
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor  # noqa: E402


def _spin_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "lang2ltl2-spin"]


@pytest.mark.parametrize("executor_type", [SingleThreadedExecutor, MultiThreadedExecutor])
def test_callbacks_run_and_exit_joins_then_shuts_down(context, executor_type) -> None:
    node = rclpy.create_node("spinning_test", context=context)
    ticks: list[float] = []
    node.create_timer(0.01, lambda: ticks.append(time.monotonic()))
    executor = executor_type(context=context)
    executor.add_node(node)
    with spinning(executor) as spun:
        assert spun is executor
        deadline = time.monotonic() + 5
        while len(ticks) < 5 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert len(ticks) >= 5
    assert not _spin_threads(), "the spin thread outlived the with block"
    assert executor._is_shutdown  # shut down only after the loop stopped
    count = len(ticks)
    time.sleep(0.1)
    assert len(ticks) == count, "callbacks ran after the with block"
    node.destroy_node()


def test_many_quick_cycles_leave_no_thread_behind(context, capfd) -> None:
    for cycle in range(20):  # the fixtures' pattern: nodes, spin, stop, destroy
        node = rclpy.create_node(f"spinning_cycle_{cycle}", context=context)
        node.create_timer(0.001, lambda: None)
        executor = MultiThreadedExecutor(num_threads=4, context=context)
        executor.add_node(node)
        with spinning(executor):
            time.sleep(0.005)
        assert not _spin_threads()
        node.destroy_node()
    gc.collect()  # a handler that failed after shutdown says so when it is collected
    assert "never retrieved" not in capfd.readouterr().err


def test_a_blocking_callback_is_reported_not_raced(context) -> None:
    node = rclpy.create_node("spinning_blocked", context=context)
    release = threading.Event()
    node.create_timer(0.01, lambda: release.wait(5))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    with pytest.raises(SpinThreadError, match="did not stop within 0.2 s"):
        with spinning(executor, join_timeout_s=0.2):
            time.sleep(0.1)  # the timer's callback is now blocking the spin thread
    assert not executor._is_shutdown  # not shut down under the running callback
    release.set()
    deadline = time.monotonic() + 5
    while _spin_threads() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not _spin_threads()
    executor.shutdown()
    node.destroy_node()


def test_a_callback_error_is_raised_on_exit(context) -> None:
    node = rclpy.create_node("spinning_error", context=context)

    def fail() -> None:
        raise ValueError("callback broke")

    node.create_timer(0.01, fail)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    with pytest.raises(ValueError, match="callback broke"):
        with spinning(executor):
            time.sleep(0.2)
    node.destroy_node()
