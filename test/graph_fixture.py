"""Start the real node graph (separate processes) for integration tests."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
READY_TIMEOUT_S = 240.0
sys.path.insert(0, str(ROOT / "tools"))

from graph_client import TopicRecorder  # noqa: E402


@dataclass
class RunningGraph:
    """The launcher process of a running graph and where its nodes log."""

    launcher: subprocess.Popen[str]
    log_dir: Path
    ready_line: str
    #: The launcher's output after READY (e.g. "READY again ..." after a node restart).
    later_lines: list[str] = field(default_factory=list)

    def logs(self) -> str:
        """Return every node's log, for failure messages."""
        return "\n".join(
            f"== {path.name}\n{path.read_text(errors='replace')[-3000:]}"
            for path in sorted(self.log_dir.glob("*.log")))


def start_graph(log_dir: Path, extra_args: list[str] | None = None) -> RunningGraph:
    """Start tools/launch_graph.py and wait for READY; raise with the logs if it fails."""
    launcher = subprocess.Popen(
        [sys.executable, str(ROOT / "tools" / "launch_graph.py"), "--log-dir", str(log_dir),
         "--ready-timeout", str(READY_TIMEOUT_S), *(extra_args or [])],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=dict(os.environ))
    assert launcher.stdout is not None
    lines: list[str] = []
    for line in launcher.stdout:
        lines.append(line)
        if line.startswith("READY"):
            graph = RunningGraph(launcher, log_dir, line.strip())
            threading.Thread(target=_drain, args=(graph,), daemon=True).start()
            return graph
    launcher.wait()
    logs = RunningGraph(launcher, log_dir, "").logs()
    raise RuntimeError(f"graph did not start: {''.join(lines)}\n{logs}")


def _drain(graph: RunningGraph) -> None:
    assert graph.launcher.stdout is not None
    for line in graph.launcher.stdout:
        graph.later_lines.append(line.strip())


def stop_graph(graph: RunningGraph, timeout_s: float = 30.0) -> int:
    """Ctrl-C the launcher as a user would; return its exit code."""
    graph.launcher.send_signal(signal.SIGINT)
    return graph.launcher.wait(timeout=timeout_s)


def ros2(*args: str, timeout_s: float = 60.0) -> subprocess.CompletedProcess[str]:
    """Run the `ros2` command line as a user would type it (ours or a real install's)."""
    return subprocess.run(["ros2", *args], capture_output=True, text=True, timeout=timeout_s,
                          env=dict(os.environ))


def recorder(topics: dict[str, Any]) -> Iterator[TopicRecorder]:
    """Yield a TopicRecorder, matched to the graph (handshake), and close it afterwards."""
    rec = TopicRecorder(topics)
    try:
        rec.handshake()
        yield rec
    finally:
        rec.close()
