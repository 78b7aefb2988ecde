#!/usr/bin/env python3
"""Benchmark of /ground_command over ROS (not a test): latency, throughput, memory, cold start.

For each map it starts the real graph (tools/launch_graph.py, every node its own process) and
measures, over the public contract:

- cold start: seconds from starting the launcher to the first command's answer, with an empty
  landmark embedding cache and with a warm one (the reg node's ``cache_dir``);
- after a warm-up, end-to-end latency of sequential calls from one client (p50/p95/p99/max);
- commands/s and latency with N concurrent clients (each a process with its own rclpy context);
- each module's time as the grounding node logs it (``timings_ms``: srer, lt, reg, spg, total),
  and the slowest sequential calls with the node's own time for them (a tail in ``total`` is
  inside the graph, a tail outside it is transport or scheduling);
- the graph's resident memory (VmRSS summed over the launcher's descendant processes).

Commands come from the map's own landmark names in ten temporal patterns (1-3 places), drawn
with a fixed seed. Timings on a shared machine are noisy: compare runs made under the same
conditions, and re-run.

    source env.sh && export ROS_DOMAIN_ID=61
    lang2ltl2 map build --city city4 -o /tmp/city4
    lang2ltl2 map build --city helsinki -o /tmp/helsinki
    python bench/bench_ros_grounding.py --quick --map /tmp/city4        # a few minutes
    python bench/bench_ros_grounding.py --map /tmp/city4 --map /tmp/helsinki --json out.json
    python bench/bench_ros_grounding.py --quick --map /tmp/city4 --param lt.torch_threads:=0
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import random
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
LAUNCHER = ROOT / "tools" / "launch_graph.py"
READY_TIMEOUT_S = 300.0
CALL_TIMEOUT_S = 30.0

#: Temporal patterns (visit, sequence, avoidance, ordering, patrol, restricted visits).
TEMPLATES = (
    "go to {a}",
    "visit {a}, then go to {b}",
    "go to {a} and always avoid {b}",
    "first go to {a}, then {b}, then {c}",
    "keep visiting {a} and {b} forever",
    "visit {a} but never go to {b}",
    "go to {a}, but do not visit {b} before {a}",
    "go to {a} at most once",
    "visit {a} and {b} in any order",
    "go to {a}, only then go to {b}, and always avoid {c}",
)
TIMINGS_LINE = re.compile(r"grounded '(?P<command>.*)' -> .* \(ms: (?P<timings>[^)]*)\)\s*$")


def commands_for_map(map_dir: Path, count: int, seed: int) -> list[str]:
    """Return ``count`` commands naming the map's landmarks, deterministic for a seed."""
    data = json.loads((map_dir / "map.json").read_text(encoding="utf-8"))
    landmarks = data["landmarks"]
    items = landmarks.values() if isinstance(landmarks, dict) else landmarks
    names = sorted({str(item.get("name", "")).strip() for item in items} - {""})
    names = [name for name in names if len(name) <= 40 and "'" not in name]
    rng = random.Random(seed)
    commands = []
    for index in range(count):
        template = TEMPLATES[index % len(TEMPLATES)]
        a, b, c = rng.sample(names, 3)
        commands.append(template.format(a=a, b=b, c=c))
    rng.shuffle(commands)
    return commands


def percentiles(values: list[float]) -> dict[str, float]:
    """Return p50/p95/p99/max/mean of ``values`` (milliseconds), nearest-rank."""
    if not values:
        return {"n": 0}
    ordered = sorted(values)

    def rank(q: float) -> float:
        return ordered[min(len(ordered) - 1, max(0, round(q * len(ordered) + 0.5) - 1))]

    return {"n": len(ordered), "p50": rank(0.50), "p95": rank(0.95), "p99": rank(0.99),
            "max": ordered[-1], "mean": statistics.fmean(ordered)}


# ---------------------------------------------------------------------------- the graph


@dataclass
class Graph:
    """A running launcher, its log folder, and when it was started."""

    launcher: subprocess.Popen[str]
    log_dir: Path
    started: float
    ready_s: float = 0.0
    output: list[str] = field(default_factory=list)


def start_graph(map_dir: Path, log_dir: Path, params: list[str]) -> Graph:
    """Start tools/launch_graph.py and wait for READY; raise with the output on failure."""
    command = [sys.executable, str(LAUNCHER), "--map", str(map_dir), "--log-dir", str(log_dir),
               "--ready-timeout", str(READY_TIMEOUT_S)]
    for param in params:
        command += ["--param", param]
    started = time.monotonic()
    launcher = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, env=dict(os.environ))
    graph = Graph(launcher, log_dir, started)
    ready = threading.Event()

    def read() -> None:
        assert launcher.stdout is not None
        for line in launcher.stdout:
            graph.output.append(line)
            if line.startswith("READY"):
                graph.ready_s = time.monotonic() - started
                ready.set()
        ready.set()

    threading.Thread(target=read, daemon=True).start()
    if not ready.wait(READY_TIMEOUT_S + 30) or not graph.ready_s:
        stop_graph(graph)
        raise RuntimeError("the graph did not start:\n" + "".join(graph.output[-30:]))
    return graph


def stop_graph(graph: Graph) -> None:
    """Ctrl-C the launcher (it stops every node), then make sure it is gone."""
    if graph.launcher.poll() is None:
        graph.launcher.send_signal(signal.SIGINT)
        try:
            graph.launcher.wait(timeout=40)
        except subprocess.TimeoutExpired:
            graph.launcher.kill()
            graph.launcher.wait(timeout=10)


def descendants(pid: int) -> list[int]:
    """Return every descendant process id of ``pid`` (from /proc/<pid>/task/*/children)."""
    found: list[int] = []
    stack = [pid]
    while stack:
        current = stack.pop()
        for task in Path(f"/proc/{current}/task").glob("*"):
            try:
                children = (task / "children").read_text().split()
            except OSError:
                continue
            for child in map(int, children):
                found.append(child)
                stack.append(child)
    return found


def graph_memory(graph: Graph) -> dict[str, Any]:
    """Return the resident memory (MiB) of each node process and their sum."""
    per_process: dict[str, float] = {}
    for pid in descendants(graph.launcher.pid):
        try:
            status = Path(f"/proc/{pid}/status").read_text()
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        rss = re.search(r"VmRSS:\s+(\d+) kB", status)
        name = next((part.decode().split(":=")[-1] for part in cmdline
                     if part.startswith(b"__node:=")), str(pid))
        if rss:
            per_process[name] = int(rss.group(1)) / 1024
    return {"total_mib": sum(per_process.values()), "per_node_mib": per_process}


# ---------------------------------------------------------------------------- clients


class Client:
    """A /ground_command client with its own rclpy context and executor."""

    def __init__(self, name: str) -> None:
        import rclpy
        from lang2ltl2_msgs.srv import GroundCommand
        from lang2ltl2_ros.spinning import spin_until_done
        from rclpy.executors import SingleThreadedExecutor

        self._rclpy = rclpy
        self._spin_until_done = spin_until_done  # not rclpy's spin_until_future_complete
        self._type = GroundCommand
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.client = self.node.create_client(GroundCommand, "ground_command")

    def wait(self, timeout_s: float = 60.0) -> None:
        """Wait for the service (once per client, never per call)."""
        if not self.client.wait_for_service(timeout_sec=timeout_s):
            raise RuntimeError("ground_command did not appear")

    def call(self, command: str) -> tuple[float, bool, str]:
        """Return (latency ms, success, ltl or error) of one call."""
        request = self._type.Request(command=command)
        start = time.perf_counter()
        future = self.client.call_async(request)
        self._spin_until_done(self.executor, future, CALL_TIMEOUT_S)
        elapsed = 1000 * (time.perf_counter() - start)
        response = future.result()
        if response is None:
            future.cancel()
            return elapsed, False, "no answer"
        return elapsed, bool(response.success), response.result.ltl or response.error

    def close(self) -> None:
        """Destroy the node and shut its context down."""
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


def _client_worker(index: int, commands: list[str], barrier: Any, queue: Any) -> None:
    """One concurrent client (a spawned process): wait at the barrier, call, report."""
    client = Client(f"bench_client_{index}")
    try:
        client.wait()
        client.call(commands[0])  # its own warm-up: discovery of this client's endpoints
        barrier.wait(timeout=120)
        start = time.perf_counter()
        results = [client.call(command)[:2] for command in commands]
        queue.put((index, start, time.perf_counter(), results))
    except Exception as error:  # noqa: BLE001 - reported to the parent
        queue.put((index, 0.0, 0.0, repr(error)))
    finally:
        client.close()


def concurrent_run(commands: list[str], clients: int, calls: int) -> dict[str, Any]:
    """Run ``clients`` processes of ``calls`` calls each at once; return throughput, latency."""
    context = multiprocessing.get_context("spawn")
    barrier = context.Barrier(clients + 1)
    queue = context.Queue()
    workers = []
    for index in range(clients):
        mine = [commands[(index * calls + k) % len(commands)] for k in range(calls)]
        worker = context.Process(target=_client_worker, args=(index, mine, barrier, queue))
        worker.start()
        workers.append(worker)
    try:
        barrier.wait(timeout=180)
        reports = [queue.get(timeout=calls * CALL_TIMEOUT_S + 60) for _ in workers]
    finally:
        for worker in workers:
            worker.join(timeout=30)
            if worker.is_alive():
                worker.kill()
    errors = [report[3] for report in reports if isinstance(report[3], str)]
    if errors:
        raise RuntimeError(f"concurrent clients failed: {errors}")
    latencies = [ms for report in reports for ms, _ok in report[3]]
    successes = sum(ok for report in reports for _ms, ok in report[3])
    wall = max(report[2] for report in reports) - min(report[1] for report in reports)
    return {"clients": clients, "calls": len(latencies), "success": successes,
            "wall_s": wall, "commands_per_s": len(latencies) / wall,
            "latency_ms": percentiles(latencies)}


# ---------------------------------------------------------------------------- the runs


def module_timings(log_file: Path, offset: int) -> list[tuple[str, dict[str, float]]]:
    """Return (command, timings_ms) of each 'grounded' line the node logged after ``offset``."""
    with open(log_file, "rb") as handle:
        handle.seek(offset)
        text = handle.read().decode("utf-8", errors="replace")
    rows = []
    for line in text.splitlines():
        match = TIMINGS_LINE.search(line)
        if match:
            timings = {}
            for part in match.group("timings").split(","):
                step, _, value = part.strip().rpartition(" ")
                timings[step] = float(value)
            rows.append((match.group("command"), timings))
    return rows


def cold_start(map_dir: Path, log_dir: Path, params: list[str], command: str) -> dict[str, Any]:
    """Start the graph, time READY and the first command's answer, stop it."""
    graph = start_graph(map_dir, log_dir, params)
    try:
        client = Client("bench_cold_client")
        try:
            client.wait()
            latency, ok, _ = client.call(command)
            first = time.monotonic() - graph.started
        finally:
            client.close()
        reg_log = (log_dir / "reg.log").read_text(errors="replace")
        hit = "from the embedding cache" in reg_log
    finally:
        stop_graph(graph)
    return {"ready_s": graph.ready_s, "first_answer_s": first, "first_call_ms": latency,
            "success": ok, "reg_cache_hit": hit}


def bench_map(map_dir: Path, args: argparse.Namespace, work: Path) -> dict[str, Any]:
    """Every measurement on one map; the graph is always stopped."""
    commands = commands_for_map(map_dir, 200, args.seed)
    cache_dir = work / f"cache_{map_dir.name}"
    shutil.rmtree(cache_dir, ignore_errors=True)
    params = [*args.param, f"reg.cache_dir:={cache_dir}"]
    result: dict[str, Any] = {"map": str(map_dir), "params": args.param}
    print(f"## {map_dir} ({len(commands)} commands, seed {args.seed})", file=sys.stderr)
    result["cold_empty_cache"] = cold_start(map_dir, work / f"logs_{map_dir.name}_cold_empty",
                                            params, commands[0])
    print(f"   cold, empty cache: {result['cold_empty_cache']}", file=sys.stderr)
    log_dir = work / f"logs_{map_dir.name}"
    graph = start_graph(map_dir, log_dir, params)
    try:
        client = Client("bench_client")
        try:
            client.wait()
            latency, ok, _ = client.call(commands[0])
            reg_log = (log_dir / "reg.log").read_text(errors="replace")
            result["cold_warm_cache"] = {
                "ready_s": graph.ready_s, "first_answer_s": time.monotonic() - graph.started,
                "first_call_ms": latency, "success": ok,
                "reg_cache_hit": "from the embedding cache" in reg_log}
            print(f"   cold, warm cache: {result['cold_warm_cache']}", file=sys.stderr)
            for command in commands[: args.warmup]:
                client.call(command)
            grounding_log = log_dir / "grounding.log"
            offset = grounding_log.stat().st_size
            sequential = []
            for index in range(args.calls):
                command = commands[index % len(commands)]
                latency, ok, answer = client.call(command)
                sequential.append((command, latency, ok, answer))
        finally:
            client.close()
        time.sleep(0.5)  # the node's last log lines reach the file
        logged = module_timings(grounding_log, offset)
        latencies = [row[1] for row in sequential]
        result["sequential"] = {
            "calls": len(sequential), "success": sum(row[2] for row in sequential),
            "latency_ms": percentiles(latencies)}
        steps = sorted({step for _, timings in logged for step in timings})
        result["modules_ms"] = {
            step: percentiles([timings[step] for _, timings in logged if step in timings])
            for step in steps}
        # The slowest calls beside the node's own time (failures log no timings).
        by_command: dict[str, list[dict[str, float]]] = {}
        for command, timings in logged:
            by_command.setdefault(command, []).append(timings)
        node_times = [by_command[row[0]].pop(0) if row[2] and by_command.get(row[0]) else None
                      for row in sequential]
        slow = sorted(range(len(sequential)), key=lambda i: -sequential[i][1])[:5]
        result["slowest"] = [
            {"command": sequential[i][0], "client_ms": sequential[i][1],
             "node_ms": node_times[i]} for i in slow]
        print(f"   sequential: {result['sequential']['latency_ms']}", file=sys.stderr)
        result["concurrent"] = concurrent_run(commands, args.clients, args.concurrent_calls)
        print(f"   concurrent: {result['concurrent']}", file=sys.stderr)
        result["memory"] = graph_memory(graph)
    finally:
        stop_graph(graph)
    return result


def markdown(results: list[dict[str, Any]]) -> str:
    """Return the results as Markdown tables."""
    def ms(stats: dict[str, float], key: str) -> str:
        return f"{stats[key]:.0f}" if key in stats else "-"

    lines = ["| map | cold, empty cache: READY / first answer (s) | cold, warm cache: READY / "
             "first answer (s) | graph RSS (MiB) |", "| --- | --- | --- | --- |"]
    for r in results:
        empty, warm = r["cold_empty_cache"], r["cold_warm_cache"]
        lines.append(f"| {Path(r['map']).name} | {empty['ready_s']:.1f} / "
                     f"{empty['first_answer_s']:.1f} | {warm['ready_s']:.1f} / "
                     f"{warm['first_answer_s']:.1f} (cache hit: {warm['reg_cache_hit']}) | "
                     f"{r['memory']['total_mib']:.0f} |")
    lines += ["", "| map | mode | calls (ok) | commands/s | p50 ms | p95 ms | p99 ms | max ms | "
              "p99/p50 |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in results:
        seq, con = r["sequential"], r["concurrent"]
        s, c = seq["latency_ms"], con["latency_ms"]
        per_s = 1000 / s["mean"] if s.get("mean") else 0.0
        lines.append(f"| {Path(r['map']).name} | 1 client, sequential | {seq['calls']} "
                     f"({seq['success']}) | {per_s:.1f} | {ms(s, 'p50')} | {ms(s, 'p95')} | "
                     f"{ms(s, 'p99')} | {ms(s, 'max')} | {s['p99'] / s['p50']:.1f} |")
        lines.append(f"| {Path(r['map']).name} | {con['clients']} clients | {con['calls']} "
                     f"({con['success']}) | {con['commands_per_s']:.1f} | {ms(c, 'p50')} | "
                     f"{ms(c, 'p95')} | {ms(c, 'p99')} | {ms(c, 'max')} | "
                     f"{c['p99'] / c['p50']:.1f} |")
    lines += ["", "| map | step (node's timings_ms, sequential) | p50 ms | p95 ms | p99 ms | "
              "max ms |", "| --- | --- | --- | --- | --- | --- |"]
    for r in results:
        for step, stats in r["modules_ms"].items():
            lines.append(f"| {Path(r['map']).name} | {step} | {ms(stats, 'p50')} | "
                         f"{ms(stats, 'p95')} | {ms(stats, 'p99')} | {ms(stats, 'max')} |")
    lines += ["", "| map | slowest sequential call | client ms | node total_ms |",
              "| --- | --- | --- | --- |"]
    for r in results:
        for row in r["slowest"]:
            node = f"{row['node_ms']['total_ms']:.0f}" if row["node_ms"] else "?"
            lines.append(f"| {Path(r['map']).name} | {row['command'][:60]} | "
                         f"{row['client_ms']:.0f} | {node} |")
    lines += ["", "| map | node | RSS MiB |", "| --- | --- | --- |"]
    for r in results:
        for node, mib in sorted(r["memory"]["per_node_mib"].items()):
            lines.append(f"| {Path(r['map']).name} | {node} | {mib:.0f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, run every map, print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", action="append", type=Path,
                        help="map folder (repeat; default /tmp/city4 and /tmp/helsinki)")
    parser.add_argument("--quick", action="store_true",
                        help="fewer calls: 20 warm-up, 100 sequential, 25 per client")
    parser.add_argument("--warmup", type=int, default=None)
    parser.add_argument("--calls", type=int, default=None, help="sequential calls")
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument("--concurrent-calls", type=int, default=None, help="calls per client")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--param", action="append", default=[],
                        help="node.name:=value for the launcher (e.g. lt.torch_threads:=0)")
    parser.add_argument("--json", type=Path, help="also write the results to FILE")
    parser.add_argument("--keep-logs", type=Path, help="copy the nodes' logs to DIR")
    args = parser.parse_args(argv)
    args.warmup = args.warmup if args.warmup is not None else (20 if args.quick else 50)
    args.calls = args.calls if args.calls is not None else (100 if args.quick else 500)
    args.concurrent_calls = args.concurrent_calls or (25 if args.quick else 200)
    maps = args.map or [Path("/tmp/city4"), Path("/tmp/helsinki")]
    for folder in maps:
        if not (folder / "map.json").is_file():
            parser.error(f"{folder} holds no map.json; build it, e.g. 'lang2ltl2 map build "
                         f"--city {folder.name} -o {folder}'")
    for name in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE",
                 "ROS_DOMAIN_ID"):
        if not os.environ.get(name):
            parser.error(f"{name} is not set; run 'source env.sh' (and export ROS_DOMAIN_ID)")
    results = []
    work = Path(tempfile.mkdtemp(prefix="bench_ros_grounding_"))
    try:
        for folder in maps:
            results.append(bench_map(folder, args, work))
    finally:
        if args.keep_logs:
            shutil.copytree(work, args.keep_logs, dirs_exist_ok=True,
                            ignore=shutil.ignore_patterns("cache_*"))
        shutil.rmtree(work, ignore_errors=True)
    print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f} at the end; "
          f"params: {args.param or 'defaults'}")
    print(markdown(results))
    if args.json:
        args.json.write_text(json.dumps({"args": {k: str(v) for k, v in vars(args).items()},
                                         "results": results}, indent=1, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
