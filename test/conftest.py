"""Integration-tier fixtures: one real node graph for the whole session (models load once).

The helpers (graph_fixture, process_check) are imported from this folder.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import process_check  # noqa: E402
from graph_fixture import RunningGraph, start_graph, stop_graph  # noqa: E402


@pytest.fixture(scope="session")
def graph(tmp_path_factory: pytest.TempPathFactory) -> Iterator[RunningGraph]:
    """The whole graph as separate processes; stopped with Ctrl-C, checked for orphans."""
    running = start_graph(tmp_path_factory.mktemp("graph_logs"))
    children = process_check.children_of(running.launcher.pid)
    yield running
    code = stop_graph(running)
    assert code == 0, f"launcher exit {code}\n{running.logs()}"
    orphans = [pid for pid in children if process_check.is_running(pid)]
    assert not orphans, f"node processes left running after Ctrl-C: {orphans}"
