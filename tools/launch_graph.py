"""Start the Lang2LTL-2 node graph as separate processes, print READY, stop it all cleanly.

The launch package has no wheel here, so this is the project's own launcher (`make up`). It
reads the same node list as the ROS launch file (lang2ltl2_grounding/config/graph.yaml),
starts each node's installed executable with the ros__parameters file graph.yaml names (the
same files the launch file passes), optionally under a namespace, and then performs a
readiness handshake: every module service answers, the REG node has the map, and
ground_command answers a request.
Only then does it print READY. SIGINT/SIGTERM (Ctrl-C) stop every node: SIGINT first, then
SIGTERM, then SIGKILL; each child also gets SIGKILL if the launcher itself dies, so no orphan
process is ever left.

A node that exits while the graph runs is started again (``--no-respawn`` turns that off: the
launcher then stops the whole graph), with the same command line and log file; the readiness
handshake runs again and the launcher prints ``READY again (node restarted, N s)``. A node that
dies ``RESPAWN_LIMIT`` times within ``RESPAWN_WINDOW_S`` is a crash loop: the graph stops.

Usage: python tools/launch_graph.py [--map DIR] [--namespace NS] [--log-dir DIR]
       [--param node.name:=value]... [--no-respawn]
       [--zenoh-listen tcp/127.0.0.1:7447 | --zenoh-connect ENDPOINT,...]

With a zenoh endpoint the graph also runs lang2ltl2_zenoh's zenoh_bridge (parameters from its
config/zenoh_bridge.yaml), and READY waits until ground_command answers over zenoh too.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import yaml

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / "ros2_ws" / "install"
GRAPH_FILE = ROOT / "ros2_ws" / "src" / "lang2ltl2_grounding" / "config" / "graph.yaml"
PR_SET_PDEATHSIG = 1
#: A node restarted this many times within RESPAWN_WINDOW_S is crash-looping: stop the graph.
RESPAWN_LIMIT = 5
RESPAWN_WINDOW_S = 60.0


@dataclass
class NodeProcess:
    """One node of the graph and its process."""

    name: str
    command: list[str]
    process: subprocess.Popen[bytes] | None = None
    log: IO[bytes] | None = field(default=None, repr=False)
    #: When (monotonic seconds) the launcher restarted this node.
    restarts: list[float] = field(default_factory=list)


def _die_with_parent() -> None:
    """In the child: ask the kernel to SIGKILL us when the launcher dies; take SIGINT."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    libc = ctypes.CDLL("libc.so.6", use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


def check_network_rule() -> None:
    """Refuse to start ROS 2 unless the loopback-only settings are in the environment."""
    problems = []
    if os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") != "LOCALHOST":
        problems.append("ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST")
    profile = os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE", "")
    if not profile or not Path(profile).is_file():
        problems.append("FASTRTPS_DEFAULT_PROFILES_FILE=<loopback profile>")
    if not os.environ.get("ROS_DOMAIN_ID"):
        problems.append("ROS_DOMAIN_ID=<id of this run>")
    if problems:
        raise SystemExit(
            "launch_graph: refusing to start ROS 2 without " + ", ".join(problems)
            + "; run 'source env.sh' first (it sets them)")


def normalize_namespace(namespace: str) -> str:
    """Return ``/ns`` for ``ns``, ``/ns``, or ``ns/``; ``""`` for none; reject a bad name."""
    name = namespace.strip().strip("/")
    if not name:
        return ""
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*(/[A-Za-z][A-Za-z0-9_]*)*", name):
        raise SystemExit(
            f"launch_graph: namespace {namespace!r} is not a ROS name; use letters, digits and "
            "underscores, starting with a letter (e.g. spot1)")
    return f"/{name}"


def parameter_file(package: str, file_name: str) -> Path:
    """Return the installed ros__parameters file of a package (share/<package>/config/)."""
    path = INSTALL / package / "share" / package / "config" / file_name
    if not path.is_file():
        raise SystemExit(f"launch_graph: {path} is missing; run 'make setup' first")
    return path


def node_commands(map_path: str | None, params: list[str],
                  namespace: str = "") -> list[NodeProcess]:
    """Return the graph's nodes with their command lines, from graph.yaml.

    Each node loads the parameter file graph.yaml names (its package's config/), then the
    ``--map`` and ``--param node.name:=value`` overrides; ``namespace`` puts every node (and
    so every relative topic, service and action) under ``/namespace``.
    """
    graph = yaml.safe_load(GRAPH_FILE.read_text())
    extra: dict[str, list[str]] = {}
    for item in params:
        node, _, assignment = item.partition(".")
        if not assignment or ":=" not in assignment:
            raise SystemExit(f"launch_graph: --param {item!r} must look like node.name:=value")
        extra.setdefault(node, []).append(assignment)
    unknown = sorted(set(extra) - {entry["name"] for entry in graph["nodes"]})
    if unknown:
        raise SystemExit(f"launch_graph: --param names no node of the graph: {', '.join(unknown)}")
    nodes = []
    for entry in graph["nodes"]:
        executable = INSTALL / entry["package"] / "lib" / entry["package"] / entry["executable"]
        if not executable.exists():
            raise SystemExit(f"launch_graph: {executable} is missing; run 'make setup' first")
        assignments = []
        if entry["name"] == "map_server" and map_path:
            assignments.append(f"map_path:={Path(map_path).resolve()}")
        assignments += extra.get(entry["name"], [])
        command = [str(executable), "--ros-args", "-r", f"__node:={entry['name']}"]
        if namespace:
            command += ["-r", f"__ns:={namespace}"]
        command += ["--params-file", str(parameter_file(entry["package"], entry["parameters"]))]
        for assignment in assignments:
            command += ["-p", assignment]
        nodes.append(NodeProcess(entry["name"], command))
    return nodes


def zenoh_bridge_command(listen: str, connect: str, namespace: str = "") -> NodeProcess:
    """Return the zenoh_bridge node (lang2ltl2_zenoh) listening on / connecting to endpoints."""
    from lang2ltl2_zenoh.core.errors import EndpointError
    from lang2ltl2_zenoh.core.session import parse_endpoints

    try:
        parse_endpoints(f"{listen},{connect}")
    except EndpointError as error:
        raise SystemExit(f"launch_graph: {error}") from None
    package = "lang2ltl2_zenoh"
    command = [str(INSTALL / package / "lib" / package / "zenoh_bridge_node"), "--ros-args",
               "-r", "__node:=zenoh_bridge"]
    if namespace:
        command += ["-r", f"__ns:={namespace}"]
    command += ["--params-file", str(parameter_file(package, "zenoh_bridge.yaml"))]
    for name, value in (("listen", listen), ("connect", connect)):
        if value:  # (rcl refuses an empty -p value)
            command += ["-p", f"{name}:={value}"]
    return NodeProcess("zenoh_bridge", command)


def start(nodes: list[NodeProcess], log_dir: Path | None) -> None:
    """Start every node process (output to the terminal, or to log_dir/<node>.log)."""
    for node in nodes:
        if log_dir is not None:
            log_dir.mkdir(parents=True, exist_ok=True)
            node.log = open(log_dir / f"{node.name}.log", "wb")  # noqa: SIM115 - closed in stop
        start_process(node)


def start_process(node: NodeProcess) -> None:
    """Start (or start again) one node's process, writing to its log when it has one."""
    output: Any = node.log
    node.process = subprocess.Popen(
        node.command, stdout=output, stderr=subprocess.STDOUT if output else None,
        preexec_fn=_die_with_parent)


def respawn_dead(nodes: list[NodeProcess]) -> list[NodeProcess]:
    """Start again every node whose process exited; return them (none: all alive).

    Raises SystemExit when a node is crash-looping (``RESPAWN_LIMIT`` restarts within
    ``RESPAWN_WINDOW_S``): restarting it again would not help.
    """
    restarted = []
    for node in nodes:
        if node.process is None or node.process.poll() is None:
            continue
        now = time.monotonic()
        node.restarts = [t for t in node.restarts if now - t < RESPAWN_WINDOW_S] + [now]
        if len(node.restarts) > RESPAWN_LIMIT:
            raise SystemExit(
                f"launch_graph: node {node.name} exited {RESPAWN_LIMIT + 1} times within "
                f"{RESPAWN_WINDOW_S:.0f} s (last code {node.process.returncode}); stopping the "
                "graph, see its log")
        print(f"launch_graph: node {node.name} exited with code {node.process.returncode}; "
              "restarting it", file=sys.stderr, flush=True)
        if node.log is not None:
            node.log.write(f"\n== launch_graph: restarting {node.name}\n".encode())
            node.log.flush()
        start_process(node)
        restarted.append(node)
    return restarted


def stop(nodes: list[NodeProcess], grace_s: float = 5.0) -> None:
    """Stop every node: SIGINT, then SIGTERM, then SIGKILL; wait for each to exit."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        alive = [n for n in nodes if n.process is not None and n.process.poll() is None]
        if not alive:
            break
        for node in alive:
            assert node.process is not None
            node.process.send_signal(sig)
        deadline = time.monotonic() + grace_s
        for node in alive:
            assert node.process is not None
            try:
                node.process.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
    for node in nodes:
        if node.log is not None:
            node.log.close()


#: How long the readiness probe waits for one answer before it asks again.
PROBE_ATTEMPT_S = 3.0


def wait_ready(nodes: list[NodeProcess], timeout_s: float, namespace: str = "",
               respawn: bool = False) -> float:
    """Block until the graph answers /ground_command; return seconds taken.

    Raises SystemExit naming the node that died (``respawn``: it is started again instead) or
    the service that never came up.
    """
    import rclpy
    from lang2ltl2_msgs.srv import GetMap, GroundCommand, GroundReferringExpressions

    started = time.monotonic()
    rclpy.init()
    from lang2ltl2_ros.spinning import spin_until_done
    from rclpy.executors import SingleThreadedExecutor

    probe = rclpy.create_node("launch_graph_readiness")
    probe_executor = SingleThreadedExecutor()
    probe_executor.add_node(probe)
    try:
        def alive_or_exit() -> None:
            if respawn:
                respawn_dead(nodes)
                return
            for node in nodes:
                if node.process is not None and node.process.poll() is not None:
                    raise SystemExit(
                        f"launch_graph: node {node.name} exited with code "
                        f"{node.process.returncode} during start-up (see its log)")

        def call(service_type: Any, name: str, request: Any) -> Any:
            client = probe.create_client(service_type, name)
            while not client.wait_for_service(timeout_sec=0.5):
                alive_or_exit()
                if time.monotonic() - started > timeout_s:
                    raise SystemExit(f"launch_graph: {name} did not come up in {timeout_s:.0f} s")
            while True:
                # A request sent just as a (restarted) server is discovered can be lost
                # without a trace: ask again every PROBE_ATTEMPT_S instead of waiting it out.
                future = client.call_async(request)
                spin_until_done(probe_executor, future, PROBE_ATTEMPT_S)
                alive_or_exit()
                response = future.result() if future.done() else None
                if response is not None:
                    return response
                client.remove_pending_request(future)
                if time.monotonic() - started > timeout_s:
                    raise SystemExit(f"launch_graph: {name} did not answer in {timeout_s:.0f} s")

        map_response = call(GetMap, f"{namespace}/get_map", GetMap.Request(include_images=False))
        if not map_response.success:
            raise SystemExit(f"launch_graph: the map server has no map: {map_response.error}")
        phrase = next((lm.name for lm in map_response.map.landmarks if lm.name), "landmark")
        while True:  # the REG node answers once the latched map reached it
            reg = call(GroundReferringExpressions, f"{namespace}/reg/ground",
                       GroundReferringExpressions.Request(expressions=[phrase], top_k=1))
            if reg.success:
                break
            if time.monotonic() - started > timeout_s:
                raise SystemExit(f"launch_graph: reg not ready in {timeout_s:.0f} s: {reg.error}")
            time.sleep(0.2)
        call(GroundCommand, f"{namespace}/ground_command", GroundCommand.Request(command=""))
    finally:
        probe_executor.shutdown()
        probe.destroy_node()
        rclpy.try_shutdown()
    return time.monotonic() - started


def main(argv: list[str] | None = None) -> int:
    """Start the graph, print READY, wait for Ctrl-C, stop it."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", help="map folder for map_server (default: bundled boston)")
    parser.add_argument("--log-dir", type=Path, help="write each node's output to DIR/<node>.log")
    parser.add_argument("--param", action="append", default=[], help="node.name:=value")
    parser.add_argument("--namespace", default="",
                        help="run the whole graph under /NAMESPACE (one robot), e.g. spot1")
    parser.add_argument("--ready-timeout", type=float, default=120.0)
    parser.add_argument("--respawn", action=argparse.BooleanOptionalAction, default=True,
                        help="start a node again when it exits while the graph runs "
                             "(default: on; --no-respawn stops the graph instead)")
    parser.add_argument("--zenoh-listen", default="",
                        help="also run the zenoh bridge, listening on e.g. tcp/127.0.0.1:7447")
    parser.add_argument("--zenoh-connect", default="",
                        help="also run the zenoh bridge, connecting to these endpoints")
    args = parser.parse_args(argv)
    check_network_rule()
    namespace = normalize_namespace(args.namespace)
    nodes = node_commands(args.map, args.param, namespace)
    if args.zenoh_listen or args.zenoh_connect:
        nodes.append(zenoh_bridge_command(args.zenoh_listen, args.zenoh_connect, namespace))

    def on_signal(signum: int, _frame: Any) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_signal)
    # Also when started from a non-interactive shell's background, which ignores SIGINT.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        start(nodes, args.log_dir)
        seconds = wait_ready(nodes, args.ready_timeout, namespace)
        if args.zenoh_listen or args.zenoh_connect:  # and ground_command answers over zenoh
            from lang2ltl2_zenoh.client import wait_until_served
            from lang2ltl2_zenoh.core.errors import ZenohBridgeError

            try:
                seconds += wait_until_served(
                    (args.zenoh_listen or args.zenoh_connect).split(","), namespace,
                    args.ready_timeout)
            except ZenohBridgeError as error:
                raise SystemExit(f"launch_graph: {error}") from None
        where = f", namespace {namespace}" if namespace else ""
        print(f"READY ({len(nodes)} nodes, domain {os.environ['ROS_DOMAIN_ID']}{where}, "
              f"{seconds:.1f} s)", flush=True)
        while True:
            if args.respawn:
                restarted = respawn_dead(nodes)
                if restarted:
                    seconds = wait_ready(nodes, args.ready_timeout, namespace, respawn=True)
                    names = ", ".join(node.name for node in restarted)
                    print(f"READY again ({names} restarted, {seconds:.1f} s)", flush=True)
            for node in nodes:
                assert node.process is not None
                if node.process.poll() is not None:
                    print(f"launch_graph: node {node.name} exited with code "
                          f"{node.process.returncode}; stopping the graph", file=sys.stderr)
                    return 1
            time.sleep(0.1)
    except KeyboardInterrupt:
        return 0
    finally:
        stop(nodes)
        print("launch_graph: all nodes stopped", file=sys.stderr, flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
