"""Run a node's coroutines on an asyncio event loop, awaiting rclpy futures without polling.

Why not rclpy's own coroutine tasks: the rclpy of Jazzy's wheels (7.1.6) resumes a task that
awaits a Future only when the executor polls its tasks again, which it does on its next
wake-up, and it skips a task that is running at that moment. When a response arrives while
its task is being polled (a MultiThreadedExecutor polls every pending task at each wake-up,
for example for each message of a 20 Hz pose stream), nothing polls it again until some
unrelated event; measured on the grounding node, a module's answer reached its waiting
coroutine after up to 2 s (rclpy fixed this in 7.1.9, which no wheel ships). An asyncio future
wakes the task that awaits it, so a node that chains service calls runs those chains here, and
its executor only takes the responses:

    loop = EventLoopThread("grounding")
    ...
    async def step():
        answer = asyncio_future(client.call_async(request), loop.loop)
        done, _ = await asyncio.wait({answer}, timeout=5.0)

    loop.submit(step())         # a concurrent.futures.Future, from any thread
    loop.close()                # cancels what still runs, waits for it, stops the thread

The client whose future is awaited must be spun by an executor (any thread); the future's
done callback hands the result to the loop with ``call_soon_threadsafe``.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import threading
from collections.abc import Coroutine
from typing import Any

__all__ = ["EventLoopThread", "asyncio_future"]

#: How long ``EventLoopThread.close`` waits for cancelled coroutines and for the thread.
CLOSE_TIMEOUT_S = 10.0


class EventLoopThread:
    """An asyncio event loop running forever in a daemon thread of its own."""

    def __init__(self, name: str) -> None:
        self._loop = asyncio.new_event_loop()
        started = threading.Event()

        def run() -> None:
            asyncio.set_event_loop(self._loop)
            self._loop.call_soon(started.set)
            self._loop.run_forever()

        self._thread = threading.Thread(target=run, name=f"{name}-asyncio", daemon=True)
        self._thread.start()
        started.wait()
        self._closed = False

    @property
    def loop(self) -> asyncio.AbstractEventLoop:
        """The running loop (for ``call_soon_threadsafe`` and friends)."""
        return self._loop

    def submit(self, coroutine: Coroutine[Any, Any, Any]) -> concurrent.futures.Future:
        """Schedule ``coroutine`` on the loop; return its future (thread-safe)."""
        if self._closed:
            coroutine.close()
            raise RuntimeError("the event loop thread is closed")
        return asyncio.run_coroutine_threadsafe(coroutine, self._loop)

    async def result_for_rclpy(self, coroutine: Coroutine[Any, Any, Any], executor: Any) -> Any:
        """Run ``coroutine`` on this loop; awaited from an rclpy task of ``executor``.

        rclpy 7.1.6 resumes the awaiting task only when the executor polls it at a wake-up
        while it is not running, so the loop wakes the executor again (after 1 ms, then
        doubling to 50 ms) until the task has resumed. A coroutine that raises raises here.
        """
        from rclpy.task import Future

        done = Future(executor=executor)
        resumed = threading.Event()

        async def run() -> None:
            try:
                done.set_result(await coroutine)
            except BaseException as error:  # noqa: BLE001 - raised again in the rclpy task
                done.set_exception(error)
            delay_s = 0.001
            while not resumed.is_set():
                executor.wake()
                await asyncio.sleep(delay_s)
                delay_s = min(2 * delay_s, 0.05)

        try:
            self.submit(run())
        except RuntimeError:  # closed: the coroutine never runs
            coroutine.close()
            raise
        try:
            return await done
        finally:
            resumed.set()

    def close(self, timeout_s: float = CLOSE_TIMEOUT_S) -> None:
        """Cancel the coroutines still running, wait for them to finish, stop the thread."""
        if self._closed:
            return
        self._closed = True

        async def cancel_all() -> None:
            tasks = [task for task in asyncio.all_tasks() if task is not asyncio.current_task()]
            for task in tasks:
                task.cancel()
            await asyncio.wait(tasks, timeout=timeout_s) if tasks else None

        try:
            asyncio.run_coroutine_threadsafe(cancel_all(), self._loop).result(timeout_s + 1.0)
        except (concurrent.futures.TimeoutError, RuntimeError):
            pass  # the loop is stuck in a callback or already stopped: stop it regardless
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout_s)
        if not self._thread.is_alive():
            self._loop.close()


def asyncio_future(future: Any, loop: asyncio.AbstractEventLoop) -> asyncio.Future:
    """Return a future of ``loop`` that settles as the rclpy ``future`` does.

    Its result is the rclpy future's result; a cancelled rclpy future cancels it. Cancelling
    the returned future does not cancel the rclpy one.
    """
    settled: asyncio.Future = loop.create_future()

    def settle(done: Any) -> None:
        if settled.done():
            return
        if done.cancelled():
            settled.cancel()
        elif done.exception() is not None:
            settled.set_exception(done.exception())
        else:
            settled.set_result(done.result())

    def on_done(done: Any) -> None:  # in whichever thread completes the rclpy future
        try:
            loop.call_soon_threadsafe(settle, done)
        except RuntimeError:  # the loop was closed meanwhile: nobody waits any more
            pass

    future.add_done_callback(on_done)
    return settled

