"""Service clients as threads or as processes, against a server that answers at once (not a test).

Separates what the ROS transport and rclpy's clients do from what the graph does: a server
process offers a /ground_command-typed service that answers immediately; N clients, either
threads of one process (each with its own rclpy context, node and executor) or processes of
their own, each make M sequential calls bounded by --timeout. Prints calls answered, calls
lost (no answer within the timeout, with the client and call index), p50 / p95 / p99 / max
latency, the loopback UDP receive-buffer drops during the run (/proc/net/snmp), and the p50 of
each client's first and last quarter of calls (--spin rclpy shows rclpy's
spin_until_future_complete getting slower with every call; the default, steps, does not).

Usage (after `source env.sh`; loopback only, ROS_DOMAIN_ID of your own):
    python bench/bench_service_clients.py --mode threads --clients 8 --calls 100
    python bench/bench_service_clients.py --mode processes --clients 8 --calls 100
    python bench/bench_service_clients.py --clients 1 --calls 2000 --spin rclpy
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import threading
import time
from pathlib import Path

SERVICE = "bench_service_clients"


def _udp_receive_drops() -> int:
    rows = [line.split() for line in Path("/proc/net/snmp").read_text().splitlines()
            if line.startswith("Udp:")]
    return int(rows[1][rows[0].index("RcvbufErrors")])


def serve() -> None:
    """The server process: answer every request at once, until killed."""
    import rclpy
    from lang2ltl2_msgs.srv import GroundCommand
    from rclpy.executors import MultiThreadedExecutor

    rclpy.init()
    node = rclpy.create_node("bench_service_server")

    def answer(request: GroundCommand.Request,
               response: GroundCommand.Response) -> GroundCommand.Response:
        response.success = True
        response.result.command = request.command
        return response

    node.create_service(GroundCommand, SERVICE, answer)
    executor = MultiThreadedExecutor(4)
    executor.add_node(node)
    print("READY", flush=True)
    executor.spin()


def calls(index: int, count: int, timeout_s: float, context: object | None = None,
          spin: str = "steps") -> dict:
    """One client: ``count`` sequential calls; return latencies (ms) and lost call indices.

    ``spin``: "steps" waits with lang2ltl2_ros.spinning.spin_until_done (the project's way),
    "rclpy" with rclpy's spin_until_future_complete (which gets slower with every call).
    """
    import rclpy
    from lang2ltl2_msgs.srv import GroundCommand
    from lang2ltl2_ros.spinning import spin_until_done
    from rclpy.executors import SingleThreadedExecutor

    rclpy.init(context=context)
    node = rclpy.create_node(f"bench_service_client_{index}", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    client = node.create_client(GroundCommand, SERVICE)
    if not client.wait_for_service(timeout_sec=30.0):
        raise RuntimeError("the bench server did not appear within 30 s")
    latencies: list[float] = []
    lost: list[int] = []
    for call in range(count):
        began = time.perf_counter()
        future = client.call_async(GroundCommand.Request(command=f"go to the cafe {index} {call}"))
        if spin == "rclpy":
            executor.spin_until_future_complete(future, timeout_sec=timeout_s)
        else:
            spin_until_done(executor, future, timeout_s)
        if future.done():
            latencies.append(1000 * (time.perf_counter() - began))
        else:
            future.cancel()
            client.remove_pending_request(future)
            lost.append(call)
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=context)
    return {"latencies": latencies, "lost": lost}


def _as_threads(clients: int, count: int, timeout_s: float, spin: str) -> list[dict]:
    import rclpy

    results: list[dict] = [{} for _ in range(clients)]

    def run(index: int) -> None:
        results[index] = calls(index, count, timeout_s, rclpy.Context(), spin)

    threads = [threading.Thread(target=run, args=(i,)) for i in range(clients)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return results


def _as_processes(clients: int, count: int, timeout_s: float, spin: str) -> list[dict]:
    workers = [subprocess.Popen([sys.executable, __file__, "--client", str(i), "--spin", spin,
                                 "--calls", str(count), "--timeout", str(timeout_s)],
                                stdout=subprocess.PIPE, text=True) for i in range(clients)]
    return [json.loads(worker.communicate()[0].strip().splitlines()[-1]) for worker in workers]


def main() -> int:
    """Run the server and the clients; print the summary line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mode", choices=("threads", "processes"), default="processes")
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument("--calls", type=int, default=100, help="calls per client")
    parser.add_argument("--timeout", type=float, default=20.0, help="per call, seconds")
    parser.add_argument("--spin", choices=("steps", "rclpy"), default="steps",
                        help="how a client waits: spin_until_done (steps) or rclpy's "
                             "spin_until_future_complete")
    parser.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--client", type=int, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        serve()
        return 0
    if args.client is not None:
        print(json.dumps(calls(args.client, args.calls, args.timeout, spin=args.spin)))
        return 0
    server = subprocess.Popen([sys.executable, __file__, "--serve"], stdout=subprocess.PIPE,
                              text=True)
    try:
        assert server.stdout is not None
        server.stdout.readline()
        drops = _udp_receive_drops()
        began = time.perf_counter()
        run = _as_threads if args.mode == "threads" else _as_processes
        results = run(args.clients, args.calls, args.timeout, args.spin)
        wall = time.perf_counter() - began
    finally:
        server.kill()
    quarter = max(1, args.calls // 4)
    first = sorted(ms for result in results for ms in result["latencies"][:quarter])
    last = sorted(ms for result in results for ms in result["latencies"][-quarter:])
    latencies = sorted(ms for result in results for ms in result["latencies"])
    lost = [(i, call) for i, result in enumerate(results) for call in result["lost"]]

    def at(share: float) -> float:
        return latencies[min(len(latencies) - 1, int(share * len(latencies)))]

    print(f"{args.mode}, spin {args.spin}: {args.clients} clients x {args.calls} calls: answered "
          f"{len(latencies)}, lost {len(lost)} {lost[:10]}, p50 {at(0.5):.1f} p95 "
          f"{at(0.95):.1f} p99 {at(0.99):.1f} max {latencies[-1]:.0f} ms, wall {wall:.0f} s, "
          f"UDP receive-buffer drops +{_udp_receive_drops() - drops}; p50 of each client's "
          f"first / last quarter of calls {first[len(first) // 2]:.1f} / "
          f"{last[len(last) // 2]:.1f} ms")
    return 1 if lost else 0


if __name__ == "__main__":
    raise SystemExit(main())
