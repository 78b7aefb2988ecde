"""Our ros2 command against live rclpy endpoints of this test, in the test run's own domain."""

from __future__ import annotations

import re
import time

import yaml
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from ros2_cli_harness import RosHarness, run_ros2, start_ros2


def test_service_call_prints_request_and_response(ros: RosHarness) -> None:
    from std_srvs.srv import SetBool

    calls = []

    def answer(request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        calls.append(request.data)
        response.success = request.data
        response.message = f'flag is {request.data}'
        return response

    ros.node.create_service(SetBool, '/ros2_cli_test/set_flag', answer)
    result = run_ros2('service', 'call', '/ros2_cli_test/set_flag', 'std_srvs/srv/SetBool',
                      '{data: true}')
    assert result.returncode == 0, result.stderr
    assert 'requester: making request: std_srvs.srv.SetBool_Request(data=True)' in result.stdout
    assert "response:\nstd_srvs.srv.SetBool_Response(success=True, message='flag is True')" \
        in result.stdout
    assert calls == [True]

    as_yaml = run_ros2('service', 'call', '/ros2_cli_test/set_flag', 'std_srvs/SetBool',
                       '{data: false}', '--yaml')
    assert as_yaml.returncode == 0, as_yaml.stderr
    response_text = as_yaml.stdout.split('response:\n', 1)[1]
    assert yaml.safe_load(response_text) == {'success': False, 'message': 'flag is False'}


def test_service_call_errors_exit_non_zero() -> None:
    missing = run_ros2('service', 'call', '/ros2_cli_test/nobody_home', 'std_srvs/srv/SetBool',
                       '{data: true}', '--wait-timeout', '1')
    assert missing.returncode == 1
    assert "service '/ros2_cli_test/nobody_home' is not available after 1 s" in missing.stderr
    bad_type = run_ros2('service', 'call', '/x', 'std_srvs/srv/SetBoo', '{data: true}')
    assert bad_type.returncode == 1
    assert "package 'std_srvs' has no srv 'SetBoo'" in bad_type.stderr
    bad_field = run_ros2('service', 'call', '/x', 'lang2ltl2_msgs/srv/GroundCommand',
                         "{comand: 'go to the bakery'}")
    assert bad_field.returncode == 1
    assert ("unknown field 'comand' in lang2ltl2_msgs/srv/GroundCommand_Request; "
            'fields are: command') in bad_field.stderr
    bad_yaml = run_ros2('topic', 'pub', '--once', '/x', 'std_msgs/msg/String', "{data: 'x'")
    assert bad_yaml.returncode == 1
    assert 'not valid YAML' in bad_yaml.stderr


def test_topic_pub_once_reaches_a_subscriber(ros: RosHarness) -> None:
    from std_msgs.msg import String

    received: list[str] = []
    ros.node.create_subscription(String, '/ros2_cli_test/nl_command',
                                 lambda message: received.append(message.data), 10)
    result = run_ros2('topic', 'pub', '--once', '/ros2_cli_test/nl_command',
                      'std_msgs/msg/String', "{data: 'go to a'}")
    assert result.returncode == 0, result.stderr
    assert "publishing #1: std_msgs.msg.String(data='go to a')" in result.stdout
    assert ros.wait_for(lambda: received == ['go to a'], timeout=5)


def test_topic_pub_once_without_subscriber_fails_after_its_wait() -> None:
    result = run_ros2('topic', 'pub', '--once', '--max-wait-time-secs', '1',
                      '/ros2_cli_test/deaf', 'std_msgs/msg/String', "{data: 'x'}")
    assert result.returncode == 1
    assert "no subscriber matched '/ros2_cli_test/deaf' within 1 s" in result.stderr


def test_topic_echo_once_of_a_latched_topic(ros: RosHarness) -> None:
    from lang2ltl2_msgs.msg import GroundedLTL, SymbolGrounding

    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    publisher = ros.node.create_publisher(GroundedLTL, '/ros2_cli_test/latched', latched)
    publisher.publish(GroundedLTL(command='go to the bakery', ltl='F bakery',
                                  groundings=[SymbolGrounding(symbol='a', landmark_id='bakery',
                                                              score=0.5)]))
    result = run_ros2('topic', 'echo', '--once', '/ros2_cli_test/latched', '--timeout', '20')
    assert result.returncode == 0, result.stderr
    assert result.stdout.endswith('---\n')
    echoed = yaml.safe_load(result.stdout.split('---\n')[0])
    assert echoed['command'] == 'go to the bakery'
    assert echoed['groundings'] == [{'symbol': 'a', 'expression': '', 'landmark_id': 'bakery',
                                     'score': 0.5, 'candidates': [], 'alternatives': []}]
    field = run_ros2('topic', 'echo', '--once', '/ros2_cli_test/latched',
                     'lang2ltl2_msgs/msg/GroundedLTL', '--field', 'ltl', '--timeout', '20')
    assert field.returncode == 0, field.stderr
    assert field.stdout == 'F bakery\n---\n'


def test_echo_streams_messages_and_graph_listings(ros: RosHarness) -> None:
    from std_msgs.msg import String

    publisher = ros.node.create_publisher(String, '/ros2_cli_test/chatter', 10)
    echo = start_ros2('topic', 'echo', '/ros2_cli_test/chatter', 'std_msgs/msg/String')
    try:
        assert ros.wait_for(lambda: publisher.get_subscription_count() > 0, timeout=15)
        for index in range(3):
            publisher.publish(String(data=f'hello {index}'))
            time.sleep(0.05)
        # Without a daemon each listing discovers the graph anew; give it time on a busy machine.
        listing_process = start_ros2('topic', 'list', '-t', '--spin-time', '4')
        nodes_process = start_ros2('node', 'list', '--spin-time', '4')
        listing, _ = listing_process.communicate(timeout=30)
        nodes, _ = nodes_process.communicate(timeout=30)
    finally:
        time.sleep(0.5)
        echo.terminate()
        output, errors = echo.communicate(timeout=10)
    assert echo.returncode == 0, errors
    assert output == ''.join(f'data: hello {index}\n---\n' for index in range(3))
    assert '/ros2_cli_test/chatter [std_msgs/msg/String]' in listing.splitlines()
    assert re.search(r'^/ros2_cli_test_\d+$', nodes, re.MULTILINE)
    assert '_ros2cli_' not in nodes  # our own hidden nodes stay hidden
