"""``ros2 topic``: list, info, type, pub, echo."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from ros2_cli import ros_session
from ros2_cli.errors import CliError
from ros2_cli.interfaces import get_message_class
from ros2_cli.message_yaml import dump_yaml, message_to_yaml, plain_value, yaml_to_message

#: ros2cli's default: echo truncates strings and arrays longer than this unless --full-length.
DEFAULT_TRUNCATE_LENGTH = 128
#: Our bound on waiting for subscribers (ros2cli waits forever): long enough for a slow graph.
DEFAULT_MATCH_WAIT_SECONDS = 10.0


def _add_qos_arguments(parser: argparse.ArgumentParser, depth_default: int) -> None:
    parser.add_argument('--qos-profile', choices=['system_default', 'sensor_data',
                                                  'services_default', 'parameters',
                                                  'parameter_events', 'action_status_default'],
                        help='accepted for compatibility; the --qos-* flags set the policies')
    parser.add_argument('--qos-depth', type=int, default=depth_default,
                        help=f'queue depth (default {depth_default})')
    parser.add_argument('--qos-history', choices=ros_session.HISTORY_CHOICES)
    parser.add_argument('--qos-reliability', choices=ros_session.RELIABILITY_CHOICES)
    parser.add_argument('--qos-durability', choices=ros_session.DURABILITY_CHOICES)


def add_arguments(subparsers: Any) -> None:
    """Register ``ros2 topic`` and its verbs."""
    topic = subparsers.add_parser('topic', help='Various topic related sub-commands')
    verbs = topic.add_subparsers(dest='verb', metavar='Commands')
    verbs.required = True

    listing = verbs.add_parser('list', help='Output a list of available topics')
    listing.add_argument('-t', '--show-types', action='store_true',
                         help='Additionally show the topic type')
    listing.add_argument('-c', '--count-topics', action='store_true',
                         help='Only display the number of topics discovered')
    listing.add_argument('--include-hidden-topics', action='store_true',
                         help='Consider hidden topics as well')
    listing.add_argument('-v', '--verbose', action='store_true',
                         help='List full details about each topic')
    listing.add_argument('--spin-time', type=float, default=ros_session.DEFAULT_SPIN_TIME,
                         help='Longest time to wait for discovery (seconds)')
    listing.set_defaults(handler=list_main)

    info = verbs.add_parser('info', help='Print information about a topic')
    info.add_argument('topic_name')
    info.add_argument('-v', '--verbose', action='store_true')
    info.add_argument('--spin-time', type=float, default=ros_session.DEFAULT_SPIN_TIME)
    info.set_defaults(handler=info_main)

    type_verb = verbs.add_parser('type', help='Print a topic\'s type')
    type_verb.add_argument('topic_name')
    type_verb.add_argument('--spin-time', type=float, default=ros_session.DEFAULT_SPIN_TIME)
    type_verb.set_defaults(handler=type_main)

    pub = verbs.add_parser('pub', help='Publish a message to a topic')
    pub.add_argument('topic_name', help="Name of the ROS topic to publish to (e.g. '/chatter')")
    pub.add_argument('message_type', help="Type of the ROS message (e.g. 'std_msgs/msg/String')")
    pub.add_argument('values', nargs='?', default='{}',
                     help="Values to fill the message with in YAML format (e.g. 'data: Hello')")
    pub.add_argument('-r', '--rate', type=float, default=1.0,
                     help='Publishing rate in Hz (default: 1)')
    pub.add_argument('-p', '--print', dest='print_nth', type=int, default=1,
                     help='Only print every N-th published message (0 prints nothing)')
    group = pub.add_mutually_exclusive_group()
    group.add_argument('-1', '--once', action='store_true', help='Publish one message and exit')
    group.add_argument('-t', '--times', type=int, default=0,
                       help='Publish this number of times and then exit')
    pub.add_argument('-w', '--wait-matching-subscriptions', type=int, default=None,
                     help='Wait until this many subscriptions match before publishing '
                          '(default 1 with --once or --times, else 0)')
    pub.add_argument('--max-wait-time-secs', type=float, default=DEFAULT_MATCH_WAIT_SECONDS,
                     help='Longest wait for matching subscriptions, then fail '
                          f'(default {DEFAULT_MATCH_WAIT_SECONDS:g}; negative waits forever)')
    pub.add_argument('--keep-alive', type=float, default=0.1,
                     help='Keep the publisher alive this long after the last message (s)')
    pub.add_argument('-n', '--node-name', help='Name of the publishing node')
    _add_qos_arguments(pub, depth_default=1)
    pub.set_defaults(handler=pub_main)

    echo = verbs.add_parser('echo', help='Output messages from a topic')
    echo.add_argument('topic_name', help="Name of the ROS topic to listen to (e.g. '/chatter')")
    echo.add_argument('message_type', nargs='?',
                      help="Type of the ROS message (e.g. 'std_msgs/msg/String'); "
                           'discovered from the graph when left out')
    _add_qos_arguments(echo, depth_default=10)
    echo.add_argument('--field', help="Echo a selected field of a message, e.g. 'header.stamp'")
    echo.add_argument('-f', '--full-length', action='store_true',
                      help='Output all elements for arrays and strings')
    echo.add_argument('-l', '--truncate-length', type=int, default=DEFAULT_TRUNCATE_LENGTH,
                      help='Length to truncate arrays and strings to (default 128)')
    echo.add_argument('--no-arr', action='store_true', help="Don't print array fields")
    echo.add_argument('--no-str', action='store_true', help="Don't print string fields")
    echo.add_argument('--flow-style', action='store_true', help='Print collections in flow style')
    echo.add_argument('--once', action='store_true', help='Print the first message and exit')
    echo.add_argument('--timeout', type=float, default=None,
                      help='Fail if no message arrives within this many seconds')
    echo.add_argument('--raw', action='store_true', help='Print the serialized bytes')
    echo.add_argument('--spin-time', type=float, default=5.0,
                      help='How long to wait for the topic to appear when its type is not given')
    echo.set_defaults(handler=echo_main)


def _visible(name: str, include_hidden: bool) -> bool:
    return include_hidden or not any(part.startswith('_') for part in name.split('/') if part)


def _topics(node: Any, include_hidden: bool) -> list[tuple[str, list[str]]]:
    return sorted((name, sorted(types)) for name, types in node.get_topic_names_and_types()
                  if _visible(name, include_hidden))


def list_main(args: argparse.Namespace) -> int:
    """``ros2 topic list [-t] [-c] [-v]``."""
    with ros_session.ros_node('topic') as node:
        topics = ros_session.settle_graph(
            node, lambda: _topics(node, args.include_hidden_topics), args.spin_time)
        if args.count_topics:
            print(len(topics))
            return 0
        for name, types in topics:
            if args.verbose:
                print(f'{name} [{", ".join(types)}] {len(node.get_publishers_info_by_topic(name))}'
                      f' publishers, {len(node.get_subscriptions_info_by_topic(name))} '
                      'subscribers')
            elif args.show_types:
                print(f'{name} [{", ".join(types)}]')
            else:
                print(name)
    return 0


def info_main(args: argparse.Namespace) -> int:
    """``ros2 topic info TOPIC [-v]``."""
    with ros_session.ros_node('topic') as node:
        topic = ros_session.expand_topic_name(node, args.topic_name)
        ros_session.spin_for(node, args.spin_time,
                             until=lambda: bool(ros_session.topic_types(node, topic)))
        types = ros_session.settle_graph(node, lambda: ros_session.topic_types(node, topic),
                                         0.5, minimum=0.3)
        if not types:
            raise CliError(f"Unknown topic '{topic}'")
        publishers = node.get_publishers_info_by_topic(topic)
        subscriptions = node.get_subscriptions_info_by_topic(topic)
        print(f'Type: {"; ".join(types)}')
        print(f'Publisher count: {len(publishers)}')
        if args.verbose:
            for info in publishers:
                print(f'\n{info}')
        print(f'Subscription count: {len(subscriptions)}')
        if args.verbose:
            for info in subscriptions:
                print(f'\n{info}')
    return 0


def type_main(args: argparse.Namespace) -> int:
    """``ros2 topic type TOPIC``."""
    with ros_session.ros_node('topic') as node:
        topic = ros_session.expand_topic_name(node, args.topic_name)
        ros_session.spin_for(node, args.spin_time,
                             until=lambda: bool(ros_session.topic_types(node, topic)))
        types = ros_session.topic_types(node, topic)
        if not types:
            raise CliError(f"Unknown topic '{topic}'")
        for each in types:
            print(each)
    return 0


def _wait_for_subscriptions(node: Any, publisher: Any, count: int, max_wait: float,
                            topic: str) -> None:
    if count <= 0:
        return
    if publisher.get_subscription_count() < count:
        print(f'Waiting for at least {count} matching subscription(s)...', flush=True)
    matched = ros_session.spin_for(node, max_wait,
                                   until=lambda: publisher.get_subscription_count() >= count)
    if not matched:
        if ros_session.stopped(node):
            raise KeyboardInterrupt
        raise CliError(
            f"no subscriber matched '{topic}' within {max_wait:g} s "
            f'({publisher.get_subscription_count()} of {count} needed); is the node that '
            'subscribes to it running, on this ROS_DOMAIN_ID, with compatible QoS? '
            '(--max-wait-time-secs sets the wait)'
        )


def pub_main(args: argparse.Namespace) -> int:
    """``ros2 topic pub [--once] [-r RATE] [-t TIMES] TOPIC TYPE [YAML]``."""
    message_class = get_message_class(args.message_type)
    message = yaml_to_message(message_class, args.values)
    if args.rate <= 0:
        raise CliError(f'--rate must be positive; got {args.rate:g}')
    times = 1 if args.once else args.times
    wait_count = args.wait_matching_subscriptions
    if wait_count is None:
        wait_count = 1 if times else 0
    qos = ros_session.make_qos(args.qos_reliability or 'reliable',
                               args.qos_durability or 'volatile', args.qos_depth,
                               args.qos_history)
    from rclpy.duration import Duration
    from rclpy.qos import ReliabilityPolicy

    with ros_session.ros_node('topic') as node:
        topic = ros_session.expand_topic_name(node, args.topic_name)
        publisher = node.create_publisher(message_class, topic, qos)
        try:
            _wait_for_subscriptions(node, publisher, wait_count, args.max_wait_time_secs, topic)
            print('publisher: beginning loop', flush=True)
            period = 1.0 / args.rate
            count = 0
            next_time = time.monotonic()
            while not ros_session.stopped(node):
                count += 1
                publisher.publish(message)
                if args.print_nth and (count - 1) % args.print_nth == 0:
                    print(f'publishing #{count}: {message!r}\n', flush=True)
                if times and count >= times:
                    break
                next_time += period
                ros_session.spin_for(node, max(0.0, next_time - time.monotonic()))
            if qos.reliability == ReliabilityPolicy.RELIABLE and not ros_session.stopped(node):
                publisher.wait_for_all_acked(Duration(seconds=2))
            if args.keep_alive > 0:
                ros_session.spin_for(node, args.keep_alive)
        except KeyboardInterrupt:
            pass
    return 0


def _select_field(message: Any, field: str) -> Any:
    value = message
    for part in field.split('.'):
        if not part:
            continue
        if not hasattr(type(value), 'get_fields_and_field_types') or \
                part not in type(value).get_fields_and_field_types():
            names = (', '.join(type(value).get_fields_and_field_types())
                     if hasattr(type(value), 'get_fields_and_field_types') else 'none')
            raise CliError(f"--field '{field}': no field '{part}' here; fields are: {names}")
        value = getattr(value, part)
    return value


def format_value(value: Any, truncate_length: int | None, no_arr: bool, no_str: bool,
                 flow_style: bool) -> str:
    """Text for one echoed value (a message as YAML, a scalar as itself), newline-terminated."""
    if hasattr(type(value), 'get_fields_and_field_types'):
        return message_to_yaml(value, truncate_length, no_arr, no_str, flow_style)
    plain = plain_value(value, truncate_length, no_arr, no_str)
    if isinstance(plain, (list, dict)):
        return dump_yaml(plain, flow_style)
    return f'{plain}\n'


def _resolve_echo_type(node: Any, topic: str, given: str | None, spin_time: float) -> Any:
    if given:
        # A moment for discovery so QoS can be adapted to the publishers from the start.
        ros_session.spin_for(node, 0.5, until=lambda: bool(
            node.get_publishers_info_by_topic(topic)))
        return get_message_class(given)
    found = ros_session.spin_for(node, spin_time,
                                 until=lambda: bool(ros_session.topic_types(node, topic)))
    if not found:
        if ros_session.stopped(node):
            raise KeyboardInterrupt
        raise CliError(f"could not determine the type of '{topic}': it is not in the graph "
                       f'after {spin_time:g} s; give the type (ros2 topic echo {topic} '
                       'pkg/msg/Type) or check the publisher and ROS_DOMAIN_ID')
    ros_session.spin_for(node, 0.5, until=lambda: bool(node.get_publishers_info_by_topic(topic)))
    types = ros_session.topic_types(node, topic)
    if len(types) > 1:
        raise CliError(f"'{topic}' has more than one type ({', '.join(types)}); give one")
    return get_message_class(types[0])


def echo_main(args: argparse.Namespace) -> int:
    """``ros2 topic echo TOPIC [TYPE] [--once] [--field F] [--full-length]``.

    The subscription's QoS follows the publishers (transient local when they all are, so latched
    topics print their last message); it is re-created when publishers discovered later need a
    different QoS and nothing has arrived yet.
    """
    truncate_length = None if args.full_length else args.truncate_length
    if args.message_type:
        get_message_class(args.message_type)  # fail on a bad type before touching the network
    from rclpy.serialization import deserialize_message

    with ros_session.ros_node('echo') as node:
        topic = ros_session.expand_topic_name(node, args.topic_name)
        message_class = _resolve_echo_type(node, topic, args.message_type, args.spin_time)
        received = {'count': 0}

        def on_message(data: bytes) -> None:
            if args.once and received['count']:
                return
            received['count'] += 1
            if args.raw:
                sys.stdout.write(f'{data!r}\n---\n')
            else:
                message = deserialize_message(data, message_class)
                value = _select_field(message, args.field) if args.field else message
                sys.stdout.write(format_value(value, truncate_length, args.no_arr, args.no_str,
                                              args.flow_style))
                sys.stdout.write('---\n')
            sys.stdout.flush()

        def adapted() -> Any:
            return ros_session.adapted_subscription_qos(node, topic, args.qos_reliability,
                                                        args.qos_durability, args.qos_depth)

        qos = adapted()
        subscription = node.create_subscription(message_class, topic, on_message, qos, raw=True)
        deadline = None if args.timeout is None else time.monotonic() + args.timeout
        try:
            while not ros_session.stopped(node):
                if args.once and received['count']:
                    break
                if deadline is not None and time.monotonic() >= deadline:
                    break
                step = 0.2 if deadline is None else max(0.0, min(0.2,
                                                                 deadline - time.monotonic()))
                ros_session.spin_for(node, step, until=lambda: args.once and received['count'] > 0)
                if not received['count']:
                    wanted = adapted()
                    if ros_session.qos_key(wanted) != ros_session.qos_key(qos):
                        node.destroy_subscription(subscription)
                        qos = wanted
                        subscription = node.create_subscription(message_class, topic,
                                                                on_message, qos, raw=True)
        except KeyboardInterrupt:
            return 0
        if not received['count'] and args.timeout is not None:
            raise CliError(f"no message on '{topic}' within {args.timeout:g} s")
    return 0
