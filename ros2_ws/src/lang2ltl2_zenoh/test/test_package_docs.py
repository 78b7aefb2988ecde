"""The package's README and parameter file agree with the code (the zenoh bridge is not part of
graph.yaml, so the repository's node-reference tests do not cover it; these do)."""

from __future__ import annotations

import dataclasses
import re
import sys
from pathlib import Path

import yaml
import zenoh

PACKAGE = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(PACKAGE.parents[2] / "tools"))

import node_reference  # noqa: E402
from lang2ltl2_zenoh.nodes.zenoh_bridge_node import ZenohBridgeConfig  # noqa: E402

ENTRY = node_reference.NodeEntry(
    "lang2ltl2_zenoh", "zenoh_bridge",
    "lang2ltl2_zenoh.nodes.zenoh_bridge_node:ZenohBridgeConfig", "zenoh_bridge.yaml")


def test_the_readme_holds_the_bridge_parameter_table() -> None:
    assert node_reference.parameter_markdown(ENTRY) in (PACKAGE / "README.md").read_text(), (
        "paste the table printed by node_reference.parameter_markdown for zenoh_bridge")


def test_the_parameter_file_lists_every_parameter_at_its_default() -> None:
    values = yaml.safe_load((PACKAGE / "config" / "zenoh_bridge.yaml").read_text())
    defaults = {f.name: f.default for f in dataclasses.fields(ZenohBridgeConfig)}
    assert values["/**/zenoh_bridge"]["ros__parameters"] == defaults


def test_the_robot_overlay_names_only_real_parameters() -> None:
    values = yaml.safe_load((PACKAGE / "config" / "zenoh_robot.yaml").read_text())
    names = {f.name for f in dataclasses.fields(ZenohBridgeConfig)}
    overlay = values["/**/zenoh_bridge"]["ros__parameters"]
    assert set(overlay) <= names and overlay["ground_over_zenoh"] is True


def test_the_readme_zenoh_configurations_are_valid_zenoh_json5() -> None:
    blocks = re.findall(r"```json5\n(.*?)```", (PACKAGE / "README.md").read_text(), re.S)
    assert len(blocks) == 2
    for block in blocks:
        zenoh.Config.from_json5(block)
