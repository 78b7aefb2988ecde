#!/usr/bin/env python3
"""Benchmark (not a test): /ground_command round trip through zenoh against direct DDS.

Starts the node graph with its zenoh bridge (``tools/launch_graph.py --zenoh-listen``, as
``make up ZENOH_LISTEN=...``) in this shell's ROS domain, then times the same requests both
ways on this machine in one run, interleaved so both see the same load:

- DDS: an rclpy client calling ``/ground_command`` (the graph's own transport);
- zenoh: the ROS-free client (``lang2ltl2 ground --zenoh``) sending the CDR request to
  ``lang2ltl2/ground_command``, which the bridge answers by calling ``/ground_command``.

Two commands: an empty one (refused at once by the grounding node: the round trip is nearly
all transport) and a real one (the models run: what a user waits for). It prints the median
and p95 in milliseconds and the zenoh/DDS ratio of the medians.

    source env.sh && python bench/bench_zenoh.py [--repeats 30] [--port 7447]
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = {"empty (transport)": "", "real command": "go to Panera Bread and then the supermarket"}


def _free_port() -> int:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def main(argv: list[str] | None = None) -> int:
    """Start the graph, time both transports, print the table, stop the graph."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30, help="requests per command and path")
    parser.add_argument("--port", type=int, default=0, help="zenoh port on 127.0.0.1 (0: free)")
    args = parser.parse_args(argv)
    endpoint = f"tcp/127.0.0.1:{args.port or _free_port()}"
    launcher = subprocess.Popen(
        [sys.executable, str(ROOT / "tools" / "launch_graph.py"), "--zenoh-listen", endpoint,
         "--log-dir", "/tmp/bench_zenoh_logs"], stdout=subprocess.PIPE, text=True)
    assert launcher.stdout is not None
    try:
        for line in launcher.stdout:
            if line.startswith("READY"):
                break
        else:
            print("bench_zenoh: the graph did not start; see /tmp/bench_zenoh_logs",
                  file=sys.stderr)
            return 1
        return _measure(endpoint, args.repeats)
    finally:
        launcher.send_signal(signal.SIGINT)
        launcher.wait(60)


def _measure(endpoint: str, repeats: int) -> int:
    import rclpy
    from lang2ltl2_msgs.srv import GroundCommand
    from lang2ltl2_ros.spinning import spin_until_done
    from lang2ltl2_zenoh.client import GroundingClient
    from rclpy.executors import SingleThreadedExecutor

    rclpy.init()
    node = rclpy.create_node("bench_zenoh")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    client = node.create_client(GroundCommand, "ground_command")
    assert client.wait_for_service(timeout_sec=60)

    def over_dds(command: str) -> float:
        started = time.perf_counter()
        future = client.call_async(GroundCommand.Request(command=command))
        spin_until_done(executor, future, 60)
        assert future.result() is not None, "no DDS answer"
        return (time.perf_counter() - started) * 1000

    print(f"/ground_command round trip, {repeats} requests per row, this machine "
          f"({os.cpu_count()} CPUs), ROS domain {os.environ.get('ROS_DOMAIN_ID')}, zenoh "
          f"{endpoint}")
    print(f"{'command':<20} {'DDS p50':>9} {'DDS p95':>9} {'zenoh p50':>10} {'zenoh p95':>10} "
          f"{'ratio':>6}")
    with GroundingClient([endpoint], timeout_s=60) as zenoh_client:
        def over_zenoh(command: str) -> float:
            started = time.perf_counter()
            zenoh_client.ground(command)
            return (time.perf_counter() - started) * 1000

        for label, command in COMMANDS.items():
            over_dds(command), over_zenoh(command)  # warm-up, untimed
            dds, zen = [], []
            for _ in range(repeats):
                dds.append(over_dds(command))
                zen.append(over_zenoh(command))
            ratio = statistics.median(zen) / statistics.median(dds)
            print(f"{label:<20} {statistics.median(dds):9.2f} {_p95(dds):9.2f} "
                  f"{statistics.median(zen):10.2f} {_p95(zen):10.2f} {ratio:6.2f}")
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def _p95(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(0.95 * (len(ordered) - 1)))]


if __name__ == "__main__":
    raise SystemExit(main())
