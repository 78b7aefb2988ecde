"""declare_config: defaults, descriptions, overrides, int-for-float, type errors, README rows."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest
import rclpy
from lang2ltl2_ros.parameters import (
    ParameterTypeError,
    declare_config,
    describe,
    parameter_table,
)
from rclpy.parameter import Parameter


@dataclass(frozen=True)
class ExampleConfig:
    backend: str = field(default="embedded", metadata=describe("embedded or remote"))
    speed_mps: float = field(default=20.0, metadata=describe("walking speed"))
    top_k: int = field(default=10, metadata=describe("candidates kept"))
    explain: bool = field(default=True, metadata=describe("explain refusals"))


def make_node(context: rclpy.context.Context, overrides: list[Parameter] | None = None):
    return rclpy.create_node("parameters_test", context=context,
                             parameter_overrides=overrides or [])


def test_defaults_and_descriptions_are_declared(context):
    node = make_node(context)
    try:
        config = declare_config(node, ExampleConfig)
        assert config == ExampleConfig()
        descriptor = node.describe_parameter("speed_mps")
        assert descriptor.description == "walking speed"
        declared = set(node.get_parameters_by_prefix("").keys())
        assert {"backend", "explain", "speed_mps", "top_k"} <= declared
    finally:
        node.destroy_node()


def test_overrides_are_read_and_an_int_is_taken_for_a_float(context):
    node = make_node(context, [Parameter("speed_mps", value=3),
                               Parameter("backend", value="remote"), Parameter("top_k", value=5)])
    try:
        config = declare_config(node, ExampleConfig)
        assert config.speed_mps == 3.0 and isinstance(config.speed_mps, float)
        assert config.backend == "remote" and config.top_k == 5
    finally:
        node.destroy_node()


def test_a_wrong_type_names_the_parameter(context):
    node = make_node(context, [Parameter("speed_mps", value="fast")])
    try:
        with pytest.raises(ParameterTypeError, match="'speed_mps' must be a float"):
            declare_config(node, ExampleConfig)
    finally:
        node.destroy_node()


def test_parameter_table_lists_every_field():
    assert parameter_table(ExampleConfig)[1] == ("speed_mps", "float", "20.0", "walking speed")


def test_a_field_type_that_is_no_parameter_type_is_refused():
    @dataclass(frozen=True)
    class Bad:
        items: list = field(default_factory=list)

    with pytest.raises(TypeError, match="must be bool, int, float or str"):
        parameter_table(Bad)
