"""YAML <-> message conversion through the messages' own introspection (no ROS graph)."""

from __future__ import annotations

import array

import pytest
import ros2_cli_harness  # noqa: F401  (puts the ros2_cli package on sys.path)
import yaml
from rclpy.serialization import deserialize_message, serialize_message
from ros2_cli.errors import MessageYamlError, UnknownTypeError
from ros2_cli.interfaces import get_message_class, get_service_class, split_type_name
from ros2_cli.message_yaml import message_to_ordered_dict, message_to_yaml, yaml_to_message

ROUND_TRIPS = [
    ('std_msgs/msg/String', "{data: 'go to the bakery'}"),
    ('std_msgs/msg/Header', '{stamp: {sec: 12, nanosec: 345}, frame_id: map}'),
    ('std_msgs/msg/Float64MultiArray',
     '{layout: {dim: [{label: x, size: 3, stride: 3}]}, data: [1.5, -2, 3.25]}'),
    ('geometry_msgs/msg/PoseStamped',
     '{header: {frame_id: map}, pose: {position: {x: 1.0, y: -2.5, z: 0}, '
     'orientation: {w: 1.0}}}'),
    ('geometry_msgs/msg/PoseWithCovariance',
     '{pose: {position: {x: 3}}, covariance: [' + ', '.join(str(i) for i in range(36)) + ']}'),
    ('sensor_msgs/msg/CompressedImage',
     '{header: {frame_id: cam}, format: jpeg, data: [255, 216, 255, 0, 1, 2]}'),
    ('lang2ltl2_msgs/msg/GroundedLTL',
     "{command: 'go to a, only then b', success: true, lifted_command: 'go to a then b', "
     "lifted_ltl: 'F(a & F b) & G !c', ltl: 'F(panera_bread & F jiaho_supermarket)', "
     "spatial_predicates: [{symbol: a, expression: 'the car left of the bank', "
     "relation: 'left of', figure: car, grounds: [bank]}], "
     'groundings: [{symbol: a, expression: Panera Bread, landmark_id: panera_bread, '
     'score: 0.93, candidates: [{landmark_id: panera_bread, score: 0.93}, '
     '{landmark_id: cafe, score: 0.41}]}, {symbol: b, landmark_id: jiaho_supermarket}], '
     'map_name: boston}'),
    ('lang2ltl2_msgs/msg/SemanticMap',
     '{header: {frame_id: map}, name: boston, '
     'waypoints: [{id: wp_0, pose: {position: {x: 1, y: 2}}, '
     'annotations: [{key: street, value: Boylston}], '
     'images: [{format: png, data: [137, 80, 78, 71]}]}, {id: wp_1}], '
     'edges: [{from_id: wp_0, to_id: wp_1, length: 12.5}], '
     'landmarks: [{id: panera_bread, name: Panera Bread, tags: [{key: amenity, value: cafe}], '
     'position: {x: 4, y: 5}, waypoint_id: wp_1, captions: [a bakery], '
     'caption_sources: [embedded]}]}'),
]


@pytest.mark.parametrize(('type_name', 'text'), ROUND_TRIPS)
def test_yaml_message_yaml_round_trip(type_name: str, text: str) -> None:
    message_class = get_message_class(type_name)
    message = yaml_to_message(message_class, text)
    printed = message_to_yaml(message)
    again = yaml_to_message(message_class, printed)
    assert again == message
    assert message_to_yaml(again) == printed
    # What was given comes back (field by field, as YAML data).
    given = yaml.safe_load(text)
    shown = yaml.safe_load(printed)
    for key in given:
        if isinstance(given[key], (str, bool)):
            assert shown[key] == given[key]
    # And the message survives CDR serialization as the tools send it.
    assert deserialize_message(serialize_message(message), message_class) == message


def test_nested_sequences_are_filled() -> None:
    grounded = yaml_to_message(get_message_class('lang2ltl2_msgs/msg/GroundedLTL'),
                               ROUND_TRIPS[6][1])
    assert grounded.groundings[0].candidates[1].landmark_id == 'cafe'
    assert grounded.groundings[0].candidates[1].score == pytest.approx(0.41)
    assert grounded.spatial_predicates[0].grounds == ['bank']
    semantic_map = yaml_to_message(get_message_class('lang2ltl2_msgs/msg/SemanticMap'),
                                   ROUND_TRIPS[7][1])
    assert bytes(semantic_map.waypoints[0].images[0].data) == b'\x89PNG'
    assert semantic_map.waypoints[0].pose.position.y == 2.0
    assert semantic_map.landmarks[0].tags[0].value == 'cafe'


def test_bytes_from_yaml_binary_and_printed_as_integers() -> None:
    image_class = get_message_class('sensor_msgs/msg/CompressedImage')
    image = yaml_to_message(image_class, '{format: png, data: !!binary iVBORw==}')
    assert isinstance(image.data, array.array)
    assert bytes(image.data) == b'\x89PNG'
    assert message_to_ordered_dict(image)['data'] == [137, 80, 78, 71]


def test_time_now_and_header_auto() -> None:
    header = yaml_to_message(get_message_class('std_msgs/msg/Header'), '{stamp: now}')
    assert header.stamp.sec > 1_600_000_000
    stamped = yaml_to_message(get_message_class('geometry_msgs/msg/PointStamped'),
                              '{header: auto, point: {x: 1}}')
    assert stamped.header.stamp.sec > 1_600_000_000
    seconds = yaml_to_message(get_message_class('builtin_interfaces/msg/Time'), None)
    assert (seconds.sec, seconds.nanosec) == (0, 0)


def test_echo_truncates_long_values_unless_full_length() -> None:
    message = get_message_class('std_msgs/msg/String')(data='x' * 200)
    assert message_to_ordered_dict(message, truncate_length=128)['data'] == 'x' * 128 + '...'
    assert message_to_ordered_dict(message)['data'] == 'x' * 200
    image = get_message_class('sensor_msgs/msg/CompressedImage')(data=bytes(range(10)))
    assert message_to_ordered_dict(image, truncate_length=3)['data'] == [0, 1, 2, '...']


@pytest.mark.parametrize(('type_name', 'text', 'expected'), [
    ('std_msgs/msg/String', '{dat: 1}',
     "unknown field 'dat' in std_msgs/msg/String; fields are: data"),
    ('geometry_msgs/msg/PoseStamped', '{pose: {position: {q: 1}}}',
     "unknown field 'q' in geometry_msgs/msg/Point (at 'pose.position'); fields are: x, y, z"),
    ('geometry_msgs/msg/Point', "{x: 'far'}", "field 'x' of geometry_msgs/msg/Point is a double"),
    ('std_msgs/msg/Bool', '{data: 3}', "field 'data' of std_msgs/msg/Bool is a boolean"),
    ('std_msgs/msg/UInt8', '{data: 300}', "field 'data' of std_msgs/msg/UInt8 is an uint8"),
    ('geometry_msgs/msg/PoseWithCovariance', '{covariance: [1, 2]}',
     "field 'covariance' of geometry_msgs/msg/PoseWithCovariance is an array of exactly 36"),
    ('lang2ltl2_msgs/msg/GroundedLTL', '{groundings: [{symbol: a, candidates: [{scor: 1}]}]}',
     "unknown field 'scor' in lang2ltl2_msgs/msg/LandmarkCandidate "
     "(at 'groundings[0].candidates[0]'); fields are: landmark_id, score"),
    ('lang2ltl2_msgs/msg/GroundedLTL', '{groundings: {symbol: a}}',
     "field 'groundings' of lang2ltl2_msgs/msg/GroundedLTL is a sequence"),
    ('std_msgs/msg/String', "{data: 'x'", 'not valid YAML'),
    ('std_msgs/msg/String', '[1, 2]', 'must be a YAML mapping'),
    ('std_msgs/msg/String', '{data: "go to\\0 the bank"}',
     "field 'data' of std_msgs/msg/String holds a NUL character (\\0) at position 5"),
])
def test_errors_name_the_field(type_name: str, text: str, expected: str) -> None:
    with pytest.raises(MessageYamlError) as caught:
        yaml_to_message(get_message_class(type_name), text)
    assert expected in str(caught.value)


def test_type_names() -> None:
    assert split_type_name('std_msgs/msg/String') == ('std_msgs', 'msg', 'String')
    assert split_type_name('std_msgs/String') == ('std_msgs', None, 'String')
    assert get_message_class('std_msgs/String') is get_message_class('std_msgs/msg/String')
    assert get_service_class('std_srvs/SetBool').Request().data is False
    assert get_service_class('lang2ltl2_msgs/srv/GroundCommand').Request(command='x').command
    with pytest.raises(UnknownTypeError, match="has no msg 'Strin'.*String"):
        get_message_class('std_msgs/msg/Strin')
    with pytest.raises(UnknownTypeError, match="no Python package 'no_such_msgs'"):
        get_message_class('no_such_msgs/msg/Thing')
    with pytest.raises(UnknownTypeError, match='not a type name'):
        get_message_class('String')
    with pytest.raises(UnknownTypeError, match='is a srv type'):
        get_message_class('std_srvs/srv/SetBool')
