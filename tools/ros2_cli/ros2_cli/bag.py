"""``ros2 bag``: record, info and play rosbag2 bags (MCAP by default) with the rosbags library.

Recording stores the CDR bytes exactly as they arrived (raw subscriptions), with the message
definitions of the types as installed (custom types such as lang2ltl2_msgs are read from their
``share/<pkg>/msg/*.msg`` files), so rosbag2, rosbags, mcap and Foxglove can all read the bags.
"""

from __future__ import annotations

import argparse
import datetime
import os
import re
import sys
import time
from pathlib import Path
from typing import Any

from ros2_cli import ros_session
from ros2_cli.errors import CliError, UnknownTypeError
from ros2_cli.interfaces import find_interface_file, get_message_class, split_type_name

#: rosbag2's default discovery polling interval for new topics, in seconds.
TOPIC_POLLING_INTERVAL = 0.1
#: How long play waits for each reliable publisher's last messages to be acknowledged.
FINAL_ACK_WAIT_SECONDS = 2.0
DEFAULT_SUBSCRIBER_WAIT_SECONDS = 10.0
#: Queue depth of the recorder's subscriptions (bursts must not drop messages).
SUBSCRIPTION_DEPTH = 100


def add_arguments(subparsers: Any) -> None:
    """Register ``ros2 bag`` and its verbs."""
    bag = subparsers.add_parser('bag', help='Various rosbag related sub-commands')
    verbs = bag.add_subparsers(dest='verb', metavar='Commands')
    verbs.required = True

    record = verbs.add_parser('record', help='Record ROS data to a bag')
    record.add_argument('topics', nargs='*', help='List of topics to record')
    record.add_argument('-a', '--all', '--all-topics', dest='all_topics', action='store_true',
                        help='Record all topics')
    record.add_argument('-e', '--regex', default='',
                        help='Record only topics containing provided regular expression')
    record.add_argument('-x', '--exclude-regex', '--exclude', dest='exclude_regex', default='',
                        help='Exclude topics matching this regular expression')
    record.add_argument('--include-hidden-topics', action='store_true',
                        help='Record hidden topics too (names with a part starting with _)')
    record.add_argument('-o', '--output',
                        help='Destination of the bagfile to create (default: '
                             'rosbag2_YYYY_MM_DD-HH_MM_SS)')
    record.add_argument('-s', '--storage', default='mcap', choices=['mcap', 'sqlite3'],
                        help='Storage identifier (default: mcap)')
    record.add_argument('-p', '--polling-interval', type=int, default=100,
                        help='Time in ms to wait between querying the graph for new topics')
    record.add_argument('--max-duration', type=float, default=None,
                        help='Our extension: stop recording after this many seconds')
    record.add_argument('--max-messages', type=int, default=None,
                        help='Our extension: stop after this many messages in total')
    record.set_defaults(handler=record_main)

    info = verbs.add_parser('info', help='Print information about a bag to the screen')
    info.add_argument('bag_path', help='Bag to open')
    info.set_defaults(handler=info_main)

    play = verbs.add_parser('play', help='Play back ROS data from a bag')
    play.add_argument('bag_path', help='Bag to open')
    play.add_argument('--topics', nargs='+', default=None,
                      help='Topics to replay, separated by space (default: all)')
    play.add_argument('--exclude-topics', nargs='+', default=None,
                      help='Topics not to replay')
    play.add_argument('-r', '--rate', type=float, default=1.0,
                      help='Rate at which to play back messages (default 1.0)')
    play.add_argument('-l', '--loop', action='store_true', help='Enable loop playback')
    play.add_argument('-d', '--delay', type=float, default=0.0,
                      help='Sleep this many seconds before play')
    play.add_argument('--start-offset', type=float, default=0.0,
                      help='Start the playback this many seconds into the bag')
    play.add_argument('--wait-for-all-acked', type=int, default=-1,
                      help='Wait up to this many ms for each reliable message to be '
                           'acknowledged by its subscribers (default: do not wait per message)')
    play.add_argument('--wait-for-subscribers', action='store_true',
                      help='Our extension: before playing, wait until every replayed topic has '
                           'a subscriber (bounded by --wait-timeout)')
    play.add_argument('--wait-timeout', type=float, default=DEFAULT_SUBSCRIBER_WAIT_SECONDS,
                      help='Our extension: bound for --wait-for-subscribers, in seconds')
    play.add_argument('--discovery-wait', type=float, default=ros_session.DEFAULT_SPIN_TIME,
                      help='Our extension: before playing, wait up to this many seconds for '
                           'every replayed topic to have a subscriber, then play anyway '
                           f'(default {ros_session.DEFAULT_SPIN_TIME:g}; 0 disables). Without '
                           "it the first messages go out before discovery and are lost")
    play.add_argument('--disable-keyboard-controls', action='store_true',
                      help='Accepted for compatibility (there are no keyboard controls)')
    play.set_defaults(handler=play_main)


# --- types ---------------------------------------------------------------------------------


def _referenced_types(field_type: Any) -> list[str]:
    from rosbags.typesys.base import Nodetype

    kind, detail = field_type
    if kind == Nodetype.NAME:
        return [detail]
    if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        return _referenced_types(detail[0])
    return []


def _ensure_type(typestore: Any, type_name: str) -> None:
    """Register ``type_name`` (and what it uses) from its installed .msg file if missing."""
    from rosbags.typesys import get_types_from_msg

    if type_name in typestore.fielddefs:
        return
    package, kind, name = split_type_name(type_name)
    full_name = f'{package}/{kind or "msg"}/{name}'
    if full_name in typestore.fielddefs:
        return
    path = find_interface_file(full_name)
    types = get_types_from_msg(path.read_text(encoding='utf-8'), full_name)
    typestore.register(types)
    for _constants, fields in (types[full_name],):
        for _field_name, field_type in fields:
            for referenced in _referenced_types(field_type):
                _ensure_type(typestore, referenced)


def make_typestore(type_names: list[str] | None = None) -> Any:
    """Return the ROS 2 Jazzy typestore plus every listed type not in it (from its .msg file)."""
    from rosbags.typesys import Stores, get_typestore

    typestore = get_typestore(Stores.ROS2_JAZZY)
    for type_name in type_names or []:
        _ensure_type(typestore, type_name)
    return typestore


def _bag_qos(profile: Any) -> Any:
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    def as_time(duration: Any) -> Any:
        seconds, nanoseconds = divmod(int(duration.nanoseconds), 1_000_000_000)
        return QosTime(seconds, nanoseconds)

    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=as_time(profile.deadline),
        lifespan=as_time(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=as_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


# --- record --------------------------------------------------------------------------------


def _log(component: str, text: str) -> None:
    print(f'[INFO] [{time.time():.9f}] [{component}]: {text}', file=sys.stderr, flush=True)


def _visible(name: str, include_hidden: bool) -> bool:
    return include_hidden or not any(part.startswith('_') for part in name.split('/') if part)


class _Recorder:
    """Subscribes to the requested topics as they appear and writes what arrives."""

    def __init__(self, node: Any, writer: Any, args: argparse.Namespace,
                 requested: set[str]) -> None:
        self.node = node
        self.writer = writer
        self.args = args
        self.requested = requested
        self.regex = re.compile(args.regex) if args.regex else None
        self.exclude = re.compile(args.exclude_regex) if args.exclude_regex else None
        self.typestore = make_typestore()
        self.subscriptions: dict[str, Any] = {}
        self.connections: dict[str, Any] = {}
        self.skipped: set[str] = set()
        self.message_count = 0
        self.topic_counts: dict[str, int] = {}
        self.callbacks: dict[str, tuple[Any, Any]] = {}
        self.types: dict[str, str] = {}
        self.qos: dict[str, Any] = {}

    def wanted(self, topic: str) -> bool:
        if topic in self.subscriptions or topic in self.skipped:
            return False
        if self.exclude is not None and self.exclude.search(topic):
            return False
        if topic in self.requested:
            return True
        if self.regex is not None and self.regex.search(topic):
            return _visible(topic, self.args.include_hidden_topics)
        if self.args.all_topics:
            return _visible(topic, self.args.include_hidden_topics)
        return False

    def poll(self) -> None:
        for topic, types in self.node.get_topic_names_and_types():
            if not self.wanted(topic):
                continue
            if len(types) != 1:
                _log('rosbag2_recorder', f"Topic '{topic}' has several types "
                     f"({', '.join(types)}); not recording it")
                self.skipped.add(topic)
                continue
            self.subscribe(topic, types[0])
        self.readapt()

    def subscribe(self, topic: str, type_name: str) -> None:
        try:
            message_class = get_message_class(type_name)
            _ensure_type(self.typestore, type_name)
        except (UnknownTypeError, CliError) as error:
            _log('rosbag2_recorder', f"Not recording '{topic}': {error}")
            self.skipped.add(topic)
            return
        qos = ros_session.adapted_subscription_qos(self.node, topic, None, None,
                                                   depth=SUBSCRIPTION_DEPTH)
        self.types[topic] = type_name
        self.topic_counts[topic] = 0

        def on_message(data: bytes) -> None:
            if self.limit_reached():
                return
            received = time.time_ns()
            self.writer.write(self.connection_for(topic), received, data)
            self.message_count += 1
            self.topic_counts[topic] += 1

        self.callbacks[topic] = (message_class, on_message)
        self.qos[topic] = qos
        self.subscriptions[topic] = self._create_subscription(topic, qos)
        _log('rosbag2_recorder', f"Subscribed to topic '{topic}'")

    def _create_subscription(self, topic: str, qos: Any) -> Any:
        """Subscribe with the topic's callback; say when a publisher matches.

        A message published before the recorder's subscription matched its publisher is not
        recorded (nothing is kept for a volatile reader), so whoever drives the recording can
        wait for the "Matched topic" line of each topic before publishing.
        """
        from rclpy.event_handler import SubscriptionEventCallbacks

        def on_matched(status: Any) -> None:
            if status.current_count_change > 0:
                _log('rosbag2_recorder', f"Matched topic '{topic}' "
                     f"({status.current_count} publisher(s))")

        message_class, on_message = self.callbacks[topic]
        return self.node.create_subscription(
            message_class, topic, on_message, qos, raw=True,
            event_callbacks=SubscriptionEventCallbacks(matched=on_matched))

    def connection_for(self, topic: str) -> Any:
        """Return the bag connection of ``topic``, added at its first message.

        Added late so that the offered QoS stored with it (which play uses, e.g. to replay a
        latched topic as latched) comes from the publishers that actually sent.
        """
        connection = self.connections.get(topic)
        if connection is None:
            offered = [_bag_qos(info.qos_profile)
                       for info in self.node.get_publishers_info_by_topic(topic)]
            connection = self.writer.add_connection(topic, self.types[topic],
                                                    typestore=self.typestore,
                                                    offered_qos_profiles=offered)
            self.connections[topic] = connection
        return connection

    def finish(self) -> None:
        """Stop subscribing; topics that stayed silent still appear in the bag, with count 0."""
        for topic, subscription in self.subscriptions.items():
            self.node.destroy_subscription(subscription)
            self.connection_for(topic)

    def readapt(self) -> None:
        """Re-create silent subscriptions whose publishers, found later, need another QoS.

        A topic first seen through its subscribers gets reliable volatile; a latched publisher
        discovered afterwards needs transient local for its last message to be recorded.
        """
        for topic, subscription in list(self.subscriptions.items()):
            if self.topic_counts[topic]:
                continue
            wanted = ros_session.adapted_subscription_qos(self.node, topic, None, None,
                                                          depth=SUBSCRIPTION_DEPTH)
            if ros_session.qos_key(wanted) == ros_session.qos_key(self.qos[topic]):
                continue
            self.node.destroy_subscription(subscription)
            self.qos[topic] = wanted
            self.subscriptions[topic] = self._create_subscription(topic, wanted)

    def limit_reached(self) -> bool:
        maximum = self.args.max_messages
        return maximum is not None and self.message_count >= maximum


def _default_output() -> str:
    return datetime.datetime.now().strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


def _set_ros_distro(bag_path: Path) -> None:
    metadata = bag_path / 'metadata.yaml'
    try:
        text = metadata.read_text(encoding='utf-8')
    except OSError:
        return
    distro = os.environ.get('ROS_DISTRO', 'jazzy')
    metadata.write_text(text.replace('ros_distro: rosbags', f'ros_distro: {distro}'),
                        encoding='utf-8')


def record_main(args: argparse.Namespace) -> int:
    """``ros2 bag record -o DIR TOPICS... | --all``; SIGINT/SIGTERM stop and close the bag."""
    from rosbags.rosbag2 import StoragePlugin, Writer, WriterError

    if not args.topics and not args.all_topics and not args.regex:
        raise CliError('no topics given: name the topics to record, or use --all or --regex')
    if args.max_messages is not None and args.max_messages <= 0:
        raise CliError(f'--max-messages must be positive; got {args.max_messages}')
    output = Path(args.output or _default_output())
    if output.exists():
        raise CliError(f"Output folder '{output}' already exists; choose another -o")
    plugin = StoragePlugin.MCAP if args.storage == 'mcap' else StoragePlugin.SQLITE3
    stop = ros_session.STOP
    with ros_session.ros_node('bag') as node:
        requested = {ros_session.expand_topic_name(node, topic) for topic in args.topics}
        writer = Writer(output, version=9, storage_plugin=plugin)
        try:
            writer.open()
        except WriterError as error:
            raise CliError(f"cannot create the bag '{output}': {error}") from error
        recorder = _Recorder(node, writer, args, requested)
        try:
            _log('rosbag2_recorder', 'Listening for topics...')
            recorder.poll()
            _log('rosbag2_recorder', 'Recording...')
            started = time.monotonic()
            next_poll = started
            polling = max(0.01, args.polling_interval / 1000.0)
            while not stop and node.context.ok():
                if recorder.limit_reached():
                    _log('rosbag2_recorder', f'Recorded {recorder.message_count} messages '
                         '(--max-messages); stopping')
                    break
                if args.max_duration is not None and \
                        time.monotonic() - started >= args.max_duration:
                    _log('rosbag2_recorder', 'Reached --max-duration; stopping')
                    break
                if time.monotonic() >= next_poll:
                    recorder.poll()
                    next_poll = time.monotonic() + polling
                ros_session.spin_for(node, 0.05)
            if stop:
                _log('rosbag2_recorder', f'{stop.signal_name} received; stopping')
        finally:
            recorder.finish()
            writer.close()
            _set_ros_distro(output)
            missing = sorted(requested - set(recorder.subscriptions))
            if missing:
                _log('rosbag2_recorder', 'Never saw (nothing recorded): ' + ', '.join(missing))
            _log('rosbag2_recorder',
                 f"Recording stopped: {recorder.message_count} messages in '{output}'")
    return 0


# --- info ----------------------------------------------------------------------------------


def _load_metadata(bag_path: Path) -> dict[str, Any]:
    import yaml

    metadata_path = bag_path / 'metadata.yaml'
    if not metadata_path.is_file():
        raise CliError(f"'{bag_path}' is not a rosbag2 bag: it has no metadata.yaml")
    try:
        data = yaml.safe_load(metadata_path.read_text(encoding='utf-8'))
        return data['rosbag2_bagfile_information']
    except (yaml.YAMLError, KeyError, TypeError) as error:
        raise CliError(f'{metadata_path} is not rosbag2 metadata: {error}') from error


def _human_size(size: float) -> str:
    for unit in ('B', 'KiB', 'MiB', 'GiB'):
        if size < 1024 or unit == 'GiB':
            return f'{size:.1f} {unit}' if unit != 'B' else f'{int(size)} B'
        size /= 1024
    return f'{size:.1f} GiB'


def _format_time(nanoseconds: int) -> str:
    seconds, rest = divmod(nanoseconds, 1_000_000_000)
    stamp = datetime.datetime.fromtimestamp(seconds).strftime('%b %e %Y %H:%M:%S')
    return f'{stamp}.{rest:09d} ({seconds}.{rest:09d})'


#: What to do about a bag that cannot be read, appended to every such error.
_BROKEN_BAG_ADVICE = ('the bag is truncated or corrupt; record it again, or restore it from '
                      'a good copy')


def _open_reader(bag_path: Path) -> Any:
    """Return an open rosbags Reader of the bag; CliError naming what is broken otherwise.

    Opening reads every storage file's header and summary, so a missing, truncated or
    overwritten file is found here, before anything is printed or published.
    """
    from rosbags.rosbag2 import Reader
    from rosbags.rosbag2.errors import ReaderError

    try:
        reader = Reader(bag_path)
        reader.open()
    except ReaderError as error:
        raise CliError(f"cannot read the bag '{bag_path}': {str(error).rstrip('.')}; "
                       f'{_BROKEN_BAG_ADVICE}') from error
    except (OSError, ValueError, KeyError, EOFError) as error:
        raise CliError(f"cannot read the bag '{bag_path}' ({type(error).__name__}: {error}); "
                       f'{_BROKEN_BAG_ADVICE}') from error
    return reader


def info_main(args: argparse.Namespace) -> int:
    """``ros2 bag info DIR``, laid out like rosbag2's; a broken bag is an error, not a table."""
    bag_path = Path(args.bag_path)
    info = _load_metadata(bag_path)
    _open_reader(bag_path).close()
    files = list(info.get('relative_file_paths') or [])
    size = sum((bag_path / name).stat().st_size for name in files if (bag_path / name).exists())
    try:
        start = int(info['starting_time']['nanoseconds_since_epoch'])
        duration = int(info['duration']['nanoseconds'])
    except (KeyError, TypeError, ValueError) as error:
        raise CliError(f"{bag_path / 'metadata.yaml'} lacks the bag's times ({error!r}); "
                       f'{_BROKEN_BAG_ADVICE}') from error
    label = '{:<19}'.format
    print()
    print(label('Files:') + ('\n' + ' ' * 19).join(files))
    print(label('Bag size:') + _human_size(size))
    print(label('Storage id:') + str(info.get('storage_identifier', '')))
    print(label('ROS Distro:') + str(info.get('ros_distro', '')))
    print(label('Duration:') + f'{duration // 1_000_000_000}.{duration % 1_000_000_000:09d}s')
    print(label('Start:') + _format_time(start))
    print(label('End:') + _format_time(start + duration))
    print(label('Messages:') + str(info.get('message_count', 0)))
    topics = info.get('topics_with_message_count') or []
    lines = []
    for entry in topics:
        metadata = entry['topic_metadata']
        lines.append(f"Topic: {metadata['name']} | Type: {metadata['type']} | "
                     f"Count: {entry['message_count']} | "
                     f"Serialization Format: {metadata.get('serialization_format', 'cdr')}")
    print(label('Topic information:') + ('\n' + ' ' * 19).join(lines))
    print(label('Service:') + '0')
    print('Service information: ')
    return 0


# --- play ----------------------------------------------------------------------------------


def _publisher_qos(offered: list[Any]) -> Any:
    from rosbags.interfaces import QosDurability, QosReliability

    reliability = 'reliable'
    durability = 'volatile'
    depth = 10
    if offered:
        if all(each.reliability == QosReliability.BEST_EFFORT for each in offered):
            reliability = 'best_effort'
        if all(each.durability == QosDurability.TRANSIENT_LOCAL for each in offered):
            durability = 'transient_local'
        depth = max(depth, max(int(each.depth) for each in offered))
    return ros_session.make_qos(reliability, durability, depth)


def play_main(args: argparse.Namespace) -> int:
    """``ros2 bag play DIR [--topics ...] [-r RATE] [-l]``: original timing scaled by rate."""
    from rclpy.duration import Duration
    from rclpy.qos import ReliabilityPolicy
    from rosbags.rosbag2.errors import ReaderError

    if args.rate <= 0:
        raise CliError(f'--rate must be positive; got {args.rate:g}')
    bag_path = Path(args.bag_path)
    _load_metadata(bag_path)
    reader = _open_reader(bag_path)
    stop = ros_session.STOP
    try:
        connections = [each for each in reader.connections
                       if (args.topics is None or each.topic in args.topics)
                       and not (args.exclude_topics and each.topic in args.exclude_topics)]
        if args.topics:
            absent = sorted(set(args.topics) - {each.topic for each in reader.connections})
            if absent:
                raise CliError(f"the bag has no topic {', '.join(absent)}; it has: "
                               + ', '.join(sorted({each.topic for each in reader.connections})))
        classes = {each.topic: get_message_class(each.msgtype) for each in connections}
        with ros_session.ros_node('bag') as node:
            publishers = {}
            for connection in connections:
                if connection.topic in publishers:
                    continue
                offered = list(getattr(connection.ext, 'offered_qos_profiles', []) or [])
                publishers[connection.topic] = node.create_publisher(
                    classes[connection.topic], connection.topic, _publisher_qos(offered))
            if args.wait_for_subscribers:
                ready = ros_session.spin_for(
                    node, args.wait_timeout,
                    until=lambda: all(each.get_subscription_count() > 0
                                      for each in publishers.values()))
                if not ready and not stop:
                    waiting = [topic for topic, each in publishers.items()
                               if each.get_subscription_count() == 0]
                    raise CliError(f"no subscriber on {', '.join(waiting)} within "
                                   f'{args.wait_timeout:g} s (--wait-for-subscribers)')
            elif args.discovery_wait > 0:
                ros_session.spin_for(
                    node, args.discovery_wait,
                    until=lambda: all(each.get_subscription_count() > 0
                                      for each in publishers.values()))
            if args.delay > 0:
                ros_session.spin_for(node, args.delay)
            bag_start = reader.start_time + int(args.start_offset * 1e9)
            played = 0
            while not stop:
                wall_start = time.monotonic()
                try:
                    for connection, timestamp, data in reader.messages(connections=connections,
                                                                       start=bag_start):
                        due = wall_start + (timestamp - bag_start) / 1e9 / args.rate
                        ros_session.spin_for(node, max(0.0, due - time.monotonic()))
                        if stop or not node.context.ok():
                            break
                        publisher = publishers[connection.topic]
                        publisher.publish(bytes(data))
                        played += 1
                        if args.wait_for_all_acked >= 0 and \
                                publisher.qos_profile.reliability == ReliabilityPolicy.RELIABLE:
                            publisher.wait_for_all_acked(
                                Duration(nanoseconds=args.wait_for_all_acked * 1_000_000))
                except (ReaderError, ValueError, KeyError, EOFError) as error:
                    raise CliError(f"the bag '{bag_path}' broke off after {played} "
                                   f'messages ({type(error).__name__}: {error}); '
                                   f'{_BROKEN_BAG_ADVICE}') from error
                if not args.loop:
                    break
            for publisher in publishers.values():
                if publisher.qos_profile.reliability == ReliabilityPolicy.RELIABLE and not stop:
                    publisher.wait_for_all_acked(Duration(seconds=FINAL_ACK_WAIT_SECONDS))
            ros_session.spin_for(node, 0.1)
            _log('rosbag2_player', f'Played {played} messages from {bag_path}')
    finally:
        reader.close()
    return 0
