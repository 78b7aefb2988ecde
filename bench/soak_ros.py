"""Soak /ground_command: N concurrent clients x M calls on loopback; no lost response.

Each client is a process of its own (rclpy, one node, one DDS participant), as real clients
are, calling /ground_command one request at a time with the commands of
bags/regression_commands.txt in turn, each call bounded by ``--call-timeout``. A call that gets
no response within it is a lost response. Prints calls, answers, refusals, lost responses and
the latency percentiles (p50, p90, p99, max), and exits 1 when any response was lost.

Processes, not threads: several rclpy contexts spun from threads of one process lose about
0.7% of their responses (each then waits out its timeout) even against a trivial server,
while the same calls from processes lose none (measured on this machine, 8 x 100-200 calls),
so threads would measure the client, not the graph.

Usage: python bench/soak_ros.py [--clients 8] [--calls 1000] [--start-graph]
       (against a running graph: `make up` in another shell; --start-graph starts one)
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import queue
import statistics
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
COMMANDS_FILE = ROOT / "bags" / "regression_commands.txt"
CALL_TIMEOUT_S = 60.0
WARM_UP_TRIES, WARM_UP_TIMEOUT_S = 3, 10.0


@dataclass
class SoakResult:
    """What the clients saw: latencies of answered calls (ms), refusals and lost calls."""

    calls: int = 0
    latencies_ms: list[float] = field(default_factory=list)
    refused: int = 0
    lost: list[str] = field(default_factory=list)
    wall_s: float = 0.0
    #: first (warm-up) calls resent because the service never answered them (see _client)
    warm_up_resends: int = 0

    def percentile(self, share: float) -> float:
        """Return the latency (ms) below which ``share`` of the answered calls fall."""
        ordered = sorted(self.latencies_ms)
        if not ordered:
            return float("nan")
        return ordered[min(len(ordered) - 1, int(share * len(ordered)))]

    def report(self) -> str:
        """Return the printed summary."""
        answered = len(self.latencies_ms)
        mean = statistics.fmean(self.latencies_ms) if answered else float("nan")
        return (
            f"calls {self.calls}, answered {answered}, refused {self.refused}, "
            f"lost {len(self.lost)}, wall {self.wall_s:.1f} s, "
            f"warm-up calls resent {self.warm_up_resends}, "
            f"{answered / self.wall_s if self.wall_s else 0:.1f} answers/s\n"
            f"latency ms: p50 {self.percentile(0.50):.0f}, p90 {self.percentile(0.90):.0f}, "
            f"p99 {self.percentile(0.99):.0f}, max {max(self.latencies_ms, default=0):.0f}, "
            f"mean {mean:.0f}; p99/p50 {self.percentile(0.99) / self.percentile(0.50):.1f}")


def load_commands(path: Path = COMMANDS_FILE) -> list[str]:
    """Return the commands of the regression file (comments and blank lines left out)."""
    return [line.strip() for line in path.read_text().splitlines()
            if line.strip() and not line.startswith("#")]


def _client(index: int, calls: int, commands: list[str], service: str, call_timeout_s: float,
            start: Any, results: Any) -> None:
    """One client process: wait for the service, then its calls; put what it saw on ``results``."""
    import rclpy
    from lang2ltl2_msgs.srv import GroundCommand
    from lang2ltl2_ros.spinning import spin_until_done
    from rclpy.executors import SingleThreadedExecutor

    seen = SoakResult()
    rclpy.init()
    node = rclpy.create_node(f"soak_client_{index}_{os.getpid()}")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    client = node.create_client(GroundCommand, service)
    try:
        if not client.wait_for_service(timeout_sec=60.0):
            raise RuntimeError(f"{service} did not appear within 60 s")
        # Warm-up, not measured: a client's first request right after discovery can go
        # unanswered when the server has not yet matched the client's response reader (a
        # Fast DDS discovery race, seen once in 200 first calls on a loaded machine). Resent
        # after WARM_UP_TIMEOUT_S; the count is reported, never hidden.
        for _ in range(WARM_UP_TRIES):
            warm_up = GroundCommand.Request(command=commands[index % len(commands)])
            future = client.call_async(warm_up)
            spin_until_done(executor, future, WARM_UP_TIMEOUT_S)
            if future.done():
                break
            future.cancel()
            client.remove_pending_request(future)
            seen.warm_up_resends += 1
        else:
            raise RuntimeError(f"{service} answered none of {WARM_UP_TRIES} warm-up calls")
        start.wait()
        for call in range(calls):
            command = commands[(index + call) % len(commands)]
            began = time.perf_counter()
            future = client.call_async(GroundCommand.Request(command=command))
            spin_until_done(executor, future, call_timeout_s)
            elapsed_ms = 1000 * (time.perf_counter() - began)
            response = future.result() if future.done() else None
            seen.calls += 1
            if response is None:
                future.cancel()
                client.remove_pending_request(future)
                seen.lost.append(f"client {index} call {call}: {command!r}")
            else:
                seen.latencies_ms.append(elapsed_ms)
                seen.refused += not response.success
        results.put(("done", seen))
    except BaseException as error:  # noqa: BLE001 - reported by the parent
        start.abort()
        results.put(("error", f"client {index}: {error!r}"))
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


def soak(clients: int, calls: int, service: str = "/ground_command",
         call_timeout_s: float = CALL_TIMEOUT_S) -> SoakResult:
    """Run ``clients`` client processes of ``calls`` calls each; return what they saw."""
    commands = load_commands()
    spawn = multiprocessing.get_context("spawn")  # a fresh interpreter: no inherited rclpy
    start = spawn.Barrier(clients + 1)
    results = spawn.Queue()
    workers = [spawn.Process(target=_client, daemon=True,
                             args=(i, calls, commands, service, call_timeout_s, start, results))
               for i in range(clients)]
    for worker in workers:
        worker.start()
    try:
        start.wait(timeout=180)
    except threading.BrokenBarrierError:
        pass
    began = time.perf_counter()
    result = SoakResult()
    errors: list[str] = []
    deadline = time.monotonic() + 180 + calls * (call_timeout_s + 5)
    for _ in workers:
        try:
            kind, value = results.get(timeout=max(1.0, deadline - time.monotonic()))
        except queue.Empty:
            errors.append("a client process neither finished nor failed in time")
            break
        if kind == "error":
            errors.append(value)
            continue
        result.calls += value.calls
        result.latencies_ms += value.latencies_ms
        result.refused += value.refused
        result.lost += value.lost
        result.warm_up_resends += value.warm_up_resends
    result.wall_s = time.perf_counter() - began
    for worker in workers:
        worker.join(timeout=10)
        if worker.is_alive():
            worker.kill()
    if errors:
        raise RuntimeError(f"a soak client failed: {errors[0]}")
    return result


def main(argv: list[str] | None = None) -> int:
    """Run the soak and print its summary; exit 1 when a response was lost."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument("--calls", type=int, default=1000, help="calls per client")
    parser.add_argument("--service", default="/ground_command")
    parser.add_argument("--call-timeout", type=float, default=CALL_TIMEOUT_S)
    parser.add_argument("--start-graph", action="store_true",
                        help="start the graph (tools/launch_graph.py) for the soak, then stop it")
    args = parser.parse_args(argv)
    graph = None
    if args.start_graph:
        sys.path.insert(0, str(ROOT / "test"))
        from graph_fixture import start_graph

        graph = start_graph(Path(tempfile.mkdtemp(prefix="soak_logs_")))
        print(graph.ready_line, flush=True)
    try:
        result = soak(args.clients, args.calls, args.service, args.call_timeout)
    finally:
        if graph is not None:
            from graph_fixture import stop_graph

            stop_graph(graph)
    print(f"soak: {args.clients} clients x {args.calls} calls on {args.service}")
    print(result.report())
    for lost in result.lost[:10]:
        print(f"lost: {lost}")
    return 1 if result.lost else 0


if __name__ == "__main__":
    raise SystemExit(main())
