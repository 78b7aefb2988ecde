"""Spin a node's executor: a node process's main loop, or a background thread in tests.

:func:`spin_until_shutdown` is every node's ``main`` loop: spin until Ctrl-C or the context's
shutdown, then shut the executor down, destroy the node and shut rclpy down.

Tests and tools that drive nodes from the main thread spin an executor in a thread. Calling
``executor.shutdown()`` while that thread is still inside ``spin()`` destroys the executor's
guard condition and wait set under the waiting thread, which rclpy reports as
``InvalidHandle`` (and, rarely, a crash). :func:`spinning` owns the loop: it spins in short
``spin_once`` steps, and on exit it stops the loop, joins the thread, and only then shuts the
executor down (which waits for callbacks still running on a MultiThreadedExecutor's pool)::

    executor = MultiThreadedExecutor(num_threads=4, context=context)
    executor.add_node(node)
    with spinning(executor):
        ...  # call services, wait for messages
    node.destroy_node()  # the executor is idle and shut down here

:func:`spin_until_done` is the project's replacement for rclpy's
``spin_until_future_complete``, which in rclpy 7.1.6 leaves about 36 objects behind at every
call and gets slower with each: a client making 2,000 calls to a server that answers at once
went from 12 to 107 ms of CPU per call, while a loop of ``spin_once`` steps stays at 0.4 ms
(``python bench/bench_service_clients.py --clients 1 --calls 2000 --spin rclpy|steps``).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["SpinThreadError", "spin_until_done", "spin_until_shutdown", "spinning"]

#: How long one ``spin_once`` waits for work: how soon the loop notices it should stop.
SPIN_STEP_S = 0.05
#: How long exit waits for the loop thread, and then for running callbacks, to finish.
JOIN_TIMEOUT_S = 10.0


class SpinThreadError(RuntimeError):
    """The spin thread did not stop in time (a callback blocks); names the executor."""


@contextmanager
def spinning(executor: Any, step_s: float = SPIN_STEP_S,
             join_timeout_s: float = JOIN_TIMEOUT_S,
             shutdown: bool = True) -> Iterator[Any]:
    """Spin ``executor`` in a daemon thread for the ``with`` block; yield the executor.

    On exit the loop stops, the thread is joined (at most ``join_timeout_s``), and then, when
    ``shutdown`` is true, ``executor.shutdown(join_timeout_s)`` waits for callbacks still
    running. Raises SpinThreadError when the thread does not stop in time (shutting down
    under it would be the race this helper exists to avoid). An exception raised by a
    callback ends the loop; it is raised again on exit so the test or tool sees it.
    """
    stop = threading.Event()
    failure: list[BaseException] = []

    def loop() -> None:
        try:
            while not stop.is_set() and executor.context.ok():
                executor.spin_once(timeout_sec=step_s)
        except BaseException as error:  # noqa: BLE001 - handed to the main thread below
            if not stop.is_set() and executor.context.ok():
                failure.append(error)

    thread = threading.Thread(target=loop, name="lang2ltl2-spin", daemon=True)
    thread.start()
    try:
        yield executor
    finally:
        stop.set()
        thread.join(timeout=join_timeout_s)
        if thread.is_alive():
            raise SpinThreadError(
                f"the spin thread of {type(executor).__name__} did not stop within "
                f"{join_timeout_s:g} s (a callback is blocking); not shutting it down")
        _wait_for_handed_out(executor, time.monotonic() + join_timeout_s)
        if shutdown:
            executor.shutdown(timeout_sec=join_timeout_s)
    if failure:
        raise failure[0]


def _wait_for_handed_out(executor: Any, deadline: float) -> None:
    """Wait until the callbacks a MultiThreadedExecutor handed to its pool have run.

    ``spin_once`` of a MultiThreadedExecutor submits a handler to its thread pool and returns;
    ``shutdown()`` waits only for handlers already inside a callback, so one still queued (or
    turned away by a busy mutually exclusive group) would trigger the executor's destroyed
    guard condition afterwards ("cannot use Destroyable because destruction was requested").
    rclpy keeps those handlers in ``_futures``; a single-threaded executor has none.
    """
    for handler in list(getattr(executor, "_futures", ())):
        while not handler.done() and time.monotonic() < deadline:
            time.sleep(0.005)


def spin_until_shutdown(node: Any, executor: Any | None = None) -> None:
    """Spin ``node`` (on ``executor``, else rclpy's default) until Ctrl-C or shutdown; clean up.

    On the way out: the executor is shut down (waiting for running callbacks), then the node is
    destroyed and the context shut down; a second shutdown elsewhere is harmless.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException

    try:
        if executor is None:
            rclpy.spin(node)
        else:
            executor.add_node(node)
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if executor is not None:
            executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


def spin_until_done(executor: Any, future: Any, timeout_s: float | None = None,
                    step_s: float = SPIN_STEP_S) -> bool:
    """Spin ``executor`` until ``future`` is done or ``timeout_s`` has passed; return whether done.

    Spins in ``spin_once`` steps of at most ``step_s`` (see the module's docstring for why not
    ``spin_until_future_complete``). ``timeout_s`` None: no limit.
    """
    deadline = None if timeout_s is None else time.monotonic() + timeout_s
    while not future.done():
        remaining = step_s if deadline is None else deadline - time.monotonic()
        if remaining <= 0:
            return False
        executor.spin_once(timeout_sec=min(step_s, remaining))
    return True
