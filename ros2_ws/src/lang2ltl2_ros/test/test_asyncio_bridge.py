"""lang2ltl2_ros.asyncio_bridge: rclpy futures awaited on an asyncio loop, and the way back."""

from __future__ import annotations

import asyncio
import threading
import time
from collections.abc import Iterator

import pytest

rclpy = pytest.importorskip("rclpy")

from lang2ltl2_msgs.srv import GroundCommand  # noqa: E402
from lang2ltl2_ros.asyncio_bridge import EventLoopThread, asyncio_future  # noqa: E402
from lang2ltl2_ros.spinning import spin_until_done, spinning  # noqa: E402
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor  # noqa: E402
from rclpy.task import Future  # noqa: E402


@pytest.fixture()
def loop() -> Iterator[EventLoopThread]:
    thread = EventLoopThread("bridge-test")
    yield thread
    thread.close()


def _settle_later(action, delay_s: float = 0.05) -> None:
    threading.Timer(delay_s, action).start()


def test_asyncio_future_takes_result_exception_and_cancellation(loop: EventLoopThread) -> None:
    async def outcome(future: Future) -> object:
        try:
            return await asyncio.wait_for(asyncio_future(future, loop.loop), timeout=5.0)
        except asyncio.CancelledError:
            return "cancelled"
        except ValueError as error:
            return f"raised {error}"

    done = Future()
    _settle_later(lambda: done.set_result(42))  # from another thread, no executor
    assert loop.submit(outcome(done)).result(10) == 42
    failed = Future()
    _settle_later(lambda: failed.set_exception(ValueError("bad")))
    assert loop.submit(outcome(failed)).result(10) == "raised bad"
    dropped = Future()
    _settle_later(dropped.cancel)
    assert loop.submit(outcome(dropped)).result(10) == "cancelled"
    already = Future()
    already.set_result("early")
    assert loop.submit(outcome(already)).result(10) == "early"


def test_service_answers_reach_the_loop(context, loop: EventLoopThread) -> None:
    server = rclpy.create_node("bridge_server", context=context)

    def echo(request, response):
        response.error = request.command.upper()
        return response

    server.create_service(GroundCommand, "bridge_echo", echo)
    caller = rclpy.create_node("bridge_caller", context=context)
    client = caller.create_client(GroundCommand, "bridge_echo")
    executor = SingleThreadedExecutor(context=context)
    for node in (server, caller):
        executor.add_node(node)

    async def echo_many(count: int) -> list[str]:
        answers = []
        for index in range(count):
            future = client.call_async(GroundCommand.Request(command=f"go to cafe {index}"))
            response = await asyncio.wait_for(asyncio_future(future, loop.loop), timeout=5.0)
            answers.append(response.error)
        return answers

    with spinning(executor):
        assert client.wait_for_service(timeout_sec=10.0)
        assert loop.submit(echo_many(30)).result(60) == [f"GO TO CAFE {i}" for i in range(30)]
    for node in (server, caller):
        node.destroy_node()


def test_result_for_rclpy_resumes_a_callback_with_no_other_wake_up(
        context, loop: EventLoopThread) -> None:
    # A service callback awaiting an rclpy future set from another thread is not resumed by
    # rclpy 7.1.6 until something else wakes its executor (rclpy issue 1467); the bridge
    # wakes it. Here nothing else does: no timer, no other subscription, and the spin loop's
    # own timeout (step_s) is 2 s, so an answer within 1 s is the bridge's doing.
    node = rclpy.create_node("bridge_callback", context=context)

    async def slow_upper(text: str) -> str:
        await asyncio.sleep(0.05)
        return text.upper()

    async def handle(request, response):
        response.error = await loop.result_for_rclpy(slow_upper(request.command), node.executor)
        return response

    node.create_service(GroundCommand, "bridge_upper", handle)
    executor = MultiThreadedExecutor(num_threads=2, context=context)
    executor.add_node(node)
    caller = rclpy.create_node("bridge_upper_caller", context=context)
    client = caller.create_client(GroundCommand, "bridge_upper")
    caller_executor = SingleThreadedExecutor(context=context)
    caller_executor.add_node(caller)
    with spinning(executor, step_s=2.0):
        assert client.wait_for_service(timeout_sec=10.0)
        for value in range(10):
            began = time.monotonic()
            future = client.call_async(GroundCommand.Request(command=f"cafe {value}"))
            spin_until_done(caller_executor, future, 5.0)
            assert future.done(), f"call {value} not answered within 5 s"
            assert future.result().error == f"CAFE {value}"
            assert time.monotonic() - began < 1.0, f"call {value} waited for the spin timeout"
    caller.destroy_node()
    node.destroy_node()


def test_close_cancels_running_coroutines_and_runs_their_cleanup() -> None:
    thread = EventLoopThread("bridge-close")
    cleaned = threading.Event()

    async def forever() -> None:
        try:
            await asyncio.sleep(3600)
        finally:
            cleaned.set()

    pending = thread.submit(forever())
    time.sleep(0.05)
    began = time.monotonic()
    thread.close()
    assert cleaned.is_set()
    assert pending.cancelled()
    assert time.monotonic() - began < 5.0
    with pytest.raises(RuntimeError, match="closed"):
        thread.submit(forever())
