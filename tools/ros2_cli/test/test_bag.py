"""ros2 bag record -> info -> play round trip, with a custom lang2ltl2_msgs type in the bag."""

from __future__ import annotations

import time
from pathlib import Path

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from ros2_cli_harness import RosHarness, run_ros2, start_ros2

COMMAND_TOPIC = '/ros2_cli_test/bag/nl_command'
GROUNDED_TOPIC = '/ros2_cli_test/bag/grounded_ltl'
MAP_TOPIC = '/ros2_cli_test/bag/semantic_map'
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _messages() -> dict[str, list]:
    from diagnostic_msgs.msg import KeyValue
    from lang2ltl2_msgs.msg import (
        GroundedLTL,
        Landmark,
        LandmarkCandidate,
        SemanticMap,
        SpatialPredicate,
        SymbolGrounding,
        Waypoint,
    )
    from sensor_msgs.msg import CompressedImage
    from std_msgs.msg import String

    commands = [String(data=text) for text in
                ('go to Panera Bread', 'visit the supermarket, then the cafe', 'fly to the moon')]
    grounded = [
        GroundedLTL(command=commands[0].data, success=True, lifted_command='go to a',
                    lifted_ltl='F a', ltl='F panera_bread',
                    spatial_predicates=[SpatialPredicate(symbol='a', relation='near',
                                                         figure='bread', grounds=['bank'])],
                    groundings=[SymbolGrounding(symbol='a', landmark_id='panera_bread',
                                                score=0.91,
                                                candidates=[LandmarkCandidate(
                                                    landmark_id='panera_bread', score=0.91)])]),
        GroundedLTL(command=commands[2].data, success=False,
                    error='"fly" is not a supported action yet'),
    ]
    semantic_map = SemanticMap(
        name='boston',
        waypoints=[Waypoint(id='wp_0', annotations=[KeyValue(key='street', value='Boylston')],
                            images=[CompressedImage(format='png', data=b'\x89PNG\r\n')])],
        landmarks=[Landmark(id='panera_bread', name='Panera Bread', captions=['a bakery'])],
    )
    return {COMMAND_TOPIC: commands, GROUNDED_TOPIC: grounded, MAP_TOPIC: [semantic_map]}


def test_record_info_play_round_trip(ros: RosHarness, tmp_path: Path) -> None:
    from lang2ltl2_msgs.msg import GroundedLTL, SemanticMap
    from std_msgs.msg import String

    sent = _messages()
    classes = {COMMAND_TOPIC: String, GROUNDED_TOPIC: GroundedLTL, MAP_TOPIC: SemanticMap}
    # The recorded graph lives in a context of its own, gone before the replay.
    source = RosHarness()
    publishers = {
        COMMAND_TOPIC: source.node.create_publisher(String, COMMAND_TOPIC, 10),
        GROUNDED_TOPIC: source.node.create_publisher(GroundedLTL, GROUNDED_TOPIC, 10),
        MAP_TOPIC: source.node.create_publisher(SemanticMap, MAP_TOPIC, LATCHED),
    }
    publishers[MAP_TOPIC].publish(sent[MAP_TOPIC][0])  # latched before the recorder starts

    bag = tmp_path / 'regression_bag'
    total = sum(len(each) for each in sent.values())
    try:
        _record(source, publishers, sent, bag, total)
    finally:
        source.close()
    _check_info_and_contents(bag, sent, total)

    received: dict[str, list] = {topic: [] for topic in sent}
    for topic, message_class in classes.items():
        qos = LATCHED if topic == MAP_TOPIC else 10
        ros.node.create_subscription(message_class, topic,
                                     lambda message, topic=topic: received[topic].append(message),
                                     qos)
    started = time.monotonic()
    play = run_ros2('bag', 'play', str(bag), '--rate', '2', '--wait-for-subscribers',
                    '--wait-timeout', '20', timeout=60)
    assert play.returncode == 0, play.stderr
    assert f'Played {total} messages' in play.stderr
    assert ros.wait_for(lambda: all(len(received[topic]) == len(sent[topic]) for topic in sent),
                        timeout=5), {topic: len(each) for topic, each in received.items()}
    assert received == sent
    # Original timing scaled by the rate: commands were ~0.4 s apart, so >= 0.3 s at rate 2.
    assert time.monotonic() - started >= 0.3

    only_commands = {topic: [] for topic in sent}
    ros.node.create_subscription(String, COMMAND_TOPIC, only_commands[COMMAND_TOPIC].append, 10)
    ros.node.create_subscription(GroundedLTL, GROUNDED_TOPIC,
                                 only_commands[GROUNDED_TOPIC].append, 10)
    replay = run_ros2('bag', 'play', str(bag), '--topics', COMMAND_TOPIC, '--rate', '10',
                      '--wait-for-subscribers', timeout=60)
    assert replay.returncode == 0, replay.stderr
    assert ros.wait_for(lambda: len(only_commands[COMMAND_TOPIC]) == 3, timeout=5)
    assert only_commands[COMMAND_TOPIC] == sent[COMMAND_TOPIC]
    assert only_commands[GROUNDED_TOPIC] == []


def _record(source: RosHarness, publishers: dict, sent: dict[str, list], bag: Path,
            total: int) -> None:
    """Record the three topics with our ros2 bag record while ``source`` publishes ``sent``."""
    recorder = start_ros2('bag', 'record', '-o', str(bag), COMMAND_TOPIC, GROUNDED_TOPIC,
                          MAP_TOPIC, '--max-messages', str(total), '--max-duration', '40')
    try:
        assert source.wait_for(lambda: all(publisher.get_subscription_count() > 0
                                           for publisher in publishers.values()), timeout=20)
        for command, grounded in zip(sent[COMMAND_TOPIC], sent[GROUNDED_TOPIC] + [None],
                                     strict=True):
            publishers[COMMAND_TOPIC].publish(command)
            time.sleep(0.1)
            if grounded is not None:
                publishers[GROUNDED_TOPIC].publish(grounded)
            time.sleep(0.1)
        _, errors = recorder.communicate(timeout=40)
    finally:
        if recorder.poll() is None:
            recorder.terminate()
            recorder.communicate(timeout=10)
    assert recorder.returncode == 0, errors
    assert f"Recording stopped: {total} messages in '{bag}'" in errors
    for topic in (COMMAND_TOPIC, GROUNDED_TOPIC, MAP_TOPIC):  # what a driver can wait for
        assert f"Matched topic '{topic}' (1 publisher(s))" in errors
    assert (bag / 'metadata.yaml').is_file()
    assert list(bag.glob('*.mcap'))


def _check_info_and_contents(bag: Path, sent: dict[str, list], total: int) -> None:
    """ros2 bag info reports the bag; rosbags and mcap read it back as it was sent."""
    info = run_ros2('bag', 'info', str(bag))
    assert info.returncode == 0, info.stderr
    assert 'Storage id:        mcap' in info.stdout
    assert f'Messages:          {total}' in info.stdout
    assert (f'Topic: {GROUNDED_TOPIC} | Type: lang2ltl2_msgs/msg/GroundedLTL | Count: 2 | '
            'Serialization Format: cdr') in info.stdout
    assert f'Topic: {COMMAND_TOPIC} | Type: std_msgs/msg/String | Count: 3' in info.stdout

    _check_bag_with_rosbags(bag, sent)
    _check_bag_with_mcap(bag, sent)


def _check_bag_with_rosbags(bag: Path, sent: dict[str, list]) -> None:
    """The bag describes itself: rosbags decodes it with an empty typestore."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    decoded: dict[str, list] = {topic: [] for topic in sent}
    with AnyReader([bag], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        for connection, _timestamp, data in reader.messages():
            decoded[connection.topic].append(reader.deserialize(data, connection.msgtype))
    assert [each.data for each in decoded[COMMAND_TOPIC]] == \
        [each.data for each in sent[COMMAND_TOPIC]]
    assert [each.ltl for each in decoded[GROUNDED_TOPIC]] == ['F panera_bread', '']
    assert decoded[GROUNDED_TOPIC][0].groundings[0].candidates[0].score == 0.91
    assert decoded[GROUNDED_TOPIC][1].error == sent[GROUNDED_TOPIC][1].error
    semantic_map = decoded[MAP_TOPIC][0]
    assert bytes(semantic_map.waypoints[0].images[0].data) == b'\x89PNG\r\n'
    assert semantic_map.landmarks[0].captions == ['a bakery']


def _check_bag_with_mcap(bag: Path, sent: dict[str, list]) -> None:
    """Plain mcap sees ros2msg schemas and exactly the CDR bytes rclpy serializes."""
    from mcap.reader import make_reader

    recorded: dict[str, list[bytes]] = {topic: [] for topic in sent}
    schemas = {}
    with open(next(bag.glob('*.mcap')), 'rb') as stream:
        for schema, channel, message in make_reader(stream).iter_messages(log_time_order=True):
            recorded[channel.topic].append(message.data)
            schemas[channel.topic] = (schema.name, schema.encoding, channel.message_encoding)
            assert b'string ltl' in schema.data or channel.topic != GROUNDED_TOPIC
    assert schemas[GROUNDED_TOPIC] == ('lang2ltl2_msgs/msg/GroundedLTL', 'ros2msg', 'cdr')
    for topic, messages in sent.items():
        assert len(recorded[topic]) == len(messages)
        for data, original in zip(recorded[topic], messages, strict=True):
            # As it travelled: rclpy's CDR (alignment padding bytes are unspecified, so compare
            # decoded), plus at most the 3 bytes DDS pads a serialized payload with.
            expected = serialize_message(original)
            assert data[:2] == expected[:2] and 0 <= len(data) - len(expected) < 4
            assert deserialize_message(data, type(original)) == original


def test_record_stops_cleanly_on_sigterm(ros: RosHarness, tmp_path: Path) -> None:
    import signal

    from std_msgs.msg import String

    publisher = ros.node.create_publisher(String, '/ros2_cli_test/bag/sigterm', 10)
    bag = tmp_path / 'stopped'
    recorder = start_ros2('bag', 'record', '-o', str(bag), '/ros2_cli_test/bag/sigterm')
    try:
        assert ros.wait_for(lambda: publisher.get_subscription_count() > 0, timeout=20)
        publisher.publish(String(data='one'))
        time.sleep(0.3)
        recorder.send_signal(signal.SIGTERM)
        _, errors = recorder.communicate(timeout=20)
    finally:
        if recorder.poll() is None:
            recorder.kill()
            recorder.communicate()
    assert recorder.returncode == 0, errors
    assert 'SIGTERM received; stopping' in errors
    info = run_ros2('bag', 'info', str(bag))
    assert 'Topic: /ros2_cli_test/bag/sigterm | Type: std_msgs/msg/String | Count: 1' \
        in info.stdout
    again = run_ros2('bag', 'record', '-o', str(bag), '/x')
    assert again.returncode == 1 and 'already exists' in again.stderr
    not_a_bag = run_ros2('bag', 'info', str(tmp_path))
    assert not_a_bag.returncode == 1 and 'has no metadata.yaml' in not_a_bag.stderr


REGRESSION_BAG = Path(__file__).resolve().parents[3] / 'bags' / 'grounding_regression'


def _broken_copies(tmp_path: Path) -> dict[str, Path]:
    """Copies of the regression bag, each broken one way: truncated, overwritten, missing."""
    import shutil

    copies = {}
    for kind in ('truncated', 'overwritten', 'missing file', 'bad metadata'):
        copy = tmp_path / kind.replace(' ', '_')
        shutil.copytree(REGRESSION_BAG, copy)
        storage = next(copy.glob('*.mcap'))
        if kind == 'truncated':
            storage.write_bytes(storage.read_bytes()[: storage.stat().st_size // 2])
        elif kind == 'overwritten':
            storage.write_bytes(b'not an mcap file ' * 64)
        elif kind == 'missing file':
            storage.unlink()
        else:
            (copy / 'metadata.yaml').write_text('rosbag2_bagfile_information:\n  version: 5\n')
        copies[kind] = copy
    return copies


def test_broken_bags_get_a_clear_error_from_info_and_play(tmp_path: Path) -> None:
    for kind, bag in _broken_copies(tmp_path).items():
        for verb in ('info', 'play'):
            result = run_ros2('bag', verb, str(bag), *(['--discovery-wait', '0']
                                                       if verb == 'play' else []))
            assert result.returncode == 1, (kind, verb, result.stdout, result.stderr)
            assert 'Traceback' not in result.stderr, (kind, verb, result.stderr)
            assert f"ros2 bag {verb}: error: cannot read the bag '{bag}'" in result.stderr, (
                kind, verb, result.stderr)
            assert 'truncated or corrupt' in result.stderr, (kind, verb, result.stderr)
            assert 'Topic:' not in result.stdout, (kind, verb, result.stdout)
