"""The ROS launch files (for full ROS installs) start what the project's own launcher starts.

The launch and launch_ros packages have no wheel here, so each installed launch file is run
with recording stand-ins for their four classes; what it describes is checked against
config/graph.yaml (the node list `make up` starts), the installed executables and the
installed config files. A launch file that names a node, executable or file that does not
exist fails here instead of only in someone's full ROS install.
"""

from __future__ import annotations

import importlib.util
import sys
import types
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

import pytest
import yaml
from ament_index_python.packages import get_package_share_directory

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
import launch_graph  # noqa: E402
import node_reference  # noqa: E402


class _Recorded:
    """A stand-in launch class: keeps its arguments."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.args = args
        self.kwargs = kwargs


class LaunchDescription(_Recorded):
    """Stand-in for launch.LaunchDescription."""


class DeclareLaunchArgument(_Recorded):
    """Stand-in for launch.actions.DeclareLaunchArgument."""


class LaunchConfiguration(_Recorded):
    """Stand-in for launch.substitutions.LaunchConfiguration."""


class Node(_Recorded):
    """Stand-in for launch_ros.actions.Node."""


def _describe(monkeypatch: pytest.MonkeyPatch, package: str, file_name: str) -> list[Any]:
    """Run an installed launch file's generate_launch_description; return its actions."""
    stand_ins = {
        "launch": {"LaunchDescription": LaunchDescription},
        "launch.actions": {"DeclareLaunchArgument": DeclareLaunchArgument},
        "launch.substitutions": {"LaunchConfiguration": LaunchConfiguration},
        "launch_ros": {},
        "launch_ros.actions": {"Node": Node},
    }
    for name, attributes in stand_ins.items():
        module = types.ModuleType(name)
        module.__dict__.update(attributes)
        monkeypatch.setitem(sys.modules, name, module)
    path = Path(get_package_share_directory(package)) / "launch" / file_name
    spec = importlib.util.spec_from_file_location(f"launch_file_{package}", path)
    assert spec is not None and spec.loader is not None, f"cannot load {path}"
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    assert isinstance(description, LaunchDescription)
    return list(description.args[0])


def _nodes(actions: list[Any]) -> list[dict[str, Any]]:
    return [action.kwargs for action in actions if isinstance(action, Node)]


def _arguments(actions: list[Any]) -> set[str]:
    return {action.args[0] for action in actions if isinstance(action, DeclareLaunchArgument)}


def _check_executables(nodes: list[dict[str, Any]]) -> None:
    """Every node's executable is an installed console script of the package it names."""
    scripts = {entry.name: entry.value for entry in entry_points(group="console_scripts")}
    for node in nodes:
        target = scripts.get(node["executable"])
        assert target is not None, f"no installed executable {node['executable']!r}"
        assert target.startswith(f"{node['package']}.nodes."), (node, target)


def _check_parameter_files(nodes: list[dict[str, Any]]) -> None:
    for node in nodes:
        for parameters in node["parameters"]:
            if isinstance(parameters, str):
                assert Path(parameters).is_file(), f"{node['name']}: no file {parameters}"


def _configured(value: Any) -> str | None:
    return value.args[0] if isinstance(value, LaunchConfiguration) else None


def test_the_graph_launch_file_starts_the_graph_yaml_nodes(
        monkeypatch: pytest.MonkeyPatch) -> None:
    actions = _describe(monkeypatch, "lang2ltl2_grounding", "lang2ltl2.launch.py")
    share = Path(get_package_share_directory("lang2ltl2_grounding"))
    graph = yaml.safe_load((share / "config" / "graph.yaml").read_text())
    nodes = _nodes(actions)
    assert [(n["package"], n["executable"], n["name"]) for n in nodes] == [
        (e["package"], e["executable"], e["name"]) for e in graph["nodes"]]
    assert len(nodes) == 8
    _check_executables(nodes)
    _check_parameter_files(nodes)
    assert _arguments(actions) == {"map_path", "namespace", "respawn"}
    (map_server,) = [n for n in nodes if n["name"] == "map_server"]
    assert _configured(map_server["parameters"][1]["map_path"]) == "map_path"
    for node in nodes:  # the package's ros__parameters file graph.yaml names, and a namespace
        entry = next(e for e in graph["nodes"] if e["name"] == node["name"])
        expected = (Path(get_package_share_directory(entry["package"])) / "config"
                    / entry["parameters"])
        assert node["parameters"][0] == str(expected)
        assert _configured(node["namespace"]) == "namespace"
        assert _configured(node["respawn"]) == "respawn"  # as the launcher's --no-respawn


def test_the_launcher_passes_the_same_parameter_files_and_the_namespace() -> None:
    share = Path(get_package_share_directory("lang2ltl2_grounding"))
    graph = yaml.safe_load((share / "config" / "graph.yaml").read_text())
    nodes = launch_graph.node_commands(None, ["lt.beam_size:=2"], "/spot1")
    assert [node.name for node in nodes] == [entry["name"] for entry in graph["nodes"]]
    for node, entry in zip(nodes, graph["nodes"], strict=True):
        command = node.command
        params_file = Path(command[command.index("--params-file") + 1])
        assert params_file.resolve() == (
            Path(get_package_share_directory(entry["package"])) / "config"
            / entry["parameters"]).resolve()
        assert "__ns:=/spot1" in command
    (lt,) = [node for node in nodes if node.name == "lt"]
    assert lt.command[-2:] == ["-p", "beam_size:=2"]
    with pytest.raises(SystemExit, match="names no node"):
        launch_graph.node_commands(None, ["ltt.beam_size:=2"])
    with pytest.raises(SystemExit, match="is not a ROS name"):
        launch_graph.normalize_namespace("spot 1")
    assert launch_graph.normalize_namespace("/spot1/") == "/spot1"


@pytest.mark.parametrize("entry", node_reference.NODES, ids=lambda entry: entry.name)
def test_each_parameter_file_lists_every_parameter_with_its_default(
        entry: node_reference.NodeEntry) -> None:
    import dataclasses

    config_type = entry.config_type()
    path = Path(get_package_share_directory(entry.package)) / "config" / entry.parameter_file
    values = yaml.safe_load(path.read_text())[f"/**/{entry.name}"]["ros__parameters"]
    defaults = {field.name: field.default for field in dataclasses.fields(config_type)}
    assert values == defaults, f"{path}: {entry.name}'s entries differ from {entry.config}"


def test_the_graph_yaml_nodes_are_the_nodes_of_the_reference() -> None:
    share = Path(get_package_share_directory("lang2ltl2_grounding"))
    graph = yaml.safe_load((share / "config" / "graph.yaml").read_text())
    assert [(e["package"], e["name"], e["parameters"]) for e in graph["nodes"]] == [
        (n.package, n.name, n.parameter_file) for n in node_reference.NODES]


def test_the_planner_launch_file(monkeypatch: pytest.MonkeyPatch) -> None:
    actions = _describe(monkeypatch, "apmdp_planner", "planner.launch.py")
    nodes = _nodes(actions)
    assert [n["name"] for n in nodes] == ["planner", "sim_base"]
    _check_executables(nodes)
    _check_parameter_files(nodes)
    assert _arguments(actions) == {"speed_mps", "start_waypoint"}
    overrides = nodes[1]["parameters"][1]
    assert {k: _configured(v) for k, v in overrides.items()} == {
        "speed_mps": "speed_mps", "start_waypoint": "start_waypoint"}


def test_the_map_server_launch_file(monkeypatch: pytest.MonkeyPatch) -> None:
    actions = _describe(monkeypatch, "semantic_map", "map_server.launch.py")
    nodes = _nodes(actions)
    assert [n["name"] for n in nodes] == ["map_server"]
    _check_executables(nodes)
    _check_parameter_files(nodes)
    assert _arguments(actions) == {"map_path"}
    assert _configured(nodes[0]["parameters"][1]["map_path"]) == "map_path"
