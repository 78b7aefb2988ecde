"""The ``zenoh_bridge`` node: one ROS graph's allow-listed names carried over zenoh.

What it declares comes from :func:`lang2ltl2_zenoh.core.layout.bridge_layout` (exports,
imports, the ``ground_command`` queryable or grounding through another graph's); payloads are
the messages' CDR bytes, labelled ``application/cdr;<type>``. Every bridge declares a
liveliness token ``lang2ltl2/<namespace>/zenoh_bridge`` and logs the other bridges joining and
leaving; zenoh re-establishes a lost link to a connect endpoint by itself.

Threads: ROS callbacks run in a MultiThreadedExecutor (reentrant group); zenoh callbacks run in
zenoh's threads and never wait: a query is answered from a thread pool, which calls the local
``ground_command`` service and waits on its future (done in the executor's threads, so no
callback ever waits on another of the same executor).
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import rclpy
import zenoh
from lang2ltl2_msgs.msg import GroundedLTL
from lang2ltl2_msgs.srv import GroundCommand
from lang2ltl2_ros.parameters import declare_config, describe
from lang2ltl2_ros.qos import STREAM_QOS
from lang2ltl2_ros.spinning import spin_until_shutdown
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import String

from lang2ltl2_zenoh.conversions import MESSAGE_TYPES, failed_response
from lang2ltl2_zenoh.core.errors import ZenohBridgeError
from lang2ltl2_zenoh.core.layout import BridgeLayout, bridge_layout
from lang2ltl2_zenoh.core.query import (
    DEFAULT_MAX_PAYLOAD_BYTES,
    GROUND_RESPONSE_TYPE,
    cdr_encoding,
    check_payload_size,
    ground_command_query,
)
from lang2ltl2_zenoh.core.session import open_session
from lang2ltl2_zenoh.names import (
    CROSSING_TOPICS,
    GROUND_COMMAND_SERVICE,
    GROUNDED_LTL_TOPIC,
    NL_COMMAND_TOPIC,
)


@dataclass(frozen=True)
class ZenohBridgeConfig:
    """Parameters of the zenoh_bridge node, read once at start."""

    mode: str = field(default="peer", metadata=describe(
        "zenoh session mode: peer, client or router"))
    listen: str = field(default="", metadata=describe(
        "comma-separated endpoints to listen on, e.g. tcp/127.0.0.1:7447 (only 127.0.0.1 "
        "unless allow_non_loopback)"))
    connect: str = field(default="", metadata=describe(
        "comma-separated endpoints to connect to (retried until they answer)"))
    zenoh_namespace: str = field(default="", metadata=describe(
        "key namespace: lang2ltl2/<it>/...; empty = the node's ROS namespace"))
    export_topics: str = field(default="grounded_ltl,plan,task_status", metadata=describe(
        "topics put on zenoh (ROS -> zenoh), from nl_command, grounded_ltl, plan, task_status"))
    import_topics: str = field(default="nl_command", metadata=describe(
        "topics taken from zenoh and published here (zenoh -> ROS), same allow-list"))
    serve_ground_command: bool = field(default=True, metadata=describe(
        "answer the zenoh queryable lang2ltl2/<namespace>/ground_command with this graph's "
        "ground_command service"))
    ground_over_zenoh: bool = field(default=False, metadata=describe(
        "a graph without grounding nodes: ground nl_command and serve ground_command here "
        "through another graph's queryable"))
    grounding_namespace: str = field(default="", metadata=describe(
        "with ground_over_zenoh: the key namespace of the graph that grounds"))
    query_timeout_s: float = field(default=60.0, metadata=describe(
        "seconds to wait for a ground_command answer (local service or over zenoh)"))
    max_payload_bytes: int = field(default=DEFAULT_MAX_PAYLOAD_BYTES, metadata=describe(
        "larger payloads are refused, in both directions"))
    allow_non_loopback: bool = field(default=False, metadata=describe(
        "accept endpoints not on 127.0.0.1 (a real router; see the README)"))
    zenoh_config_file: str = field(default="", metadata=describe(
        "zenoh JSON5 configuration applied first (TLS, access control); scouting stays off"))
    executor_threads: int = field(default=4, metadata=describe(
        "threads of the node's MultiThreadedExecutor, and of its query pool"))


class ZenohBridgeNode(Node):
    """Carries a graph's allow-listed topics and ground_command over a zenoh session."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__("zenoh_bridge", **node_options)
        self.config = declare_config(self, ZenohBridgeConfig)
        config = self.config
        namespace = config.zenoh_namespace or self.get_namespace()
        self.layout: BridgeLayout = bridge_layout(
            mode=config.mode, listen=config.listen, connect=config.connect,
            namespace=namespace, export_topics=config.export_topics,
            import_topics=config.import_topics,
            serve_ground_command=config.serve_ground_command,
            ground_over_zenoh=config.ground_over_zenoh,
            grounding_namespace=config.grounding_namespace,
            max_payload_bytes=config.max_payload_bytes,
            allow_non_loopback=config.allow_non_loopback,
            zenoh_config_file=config.zenoh_config_file)
        self._limit = self.layout.max_payload_bytes
        self._group = ReentrantCallbackGroup()
        self._pool = ThreadPoolExecutor(max_workers=config.executor_threads,
                                        thread_name_prefix="zenoh_query")
        self._sequence = itertools.count(1)
        self._latest_sequence = 0
        self._lock = threading.Lock()
        self._declared: list[Any] = []
        self.session = open_session(self.layout.settings)
        try:
            self._declare()
        except Exception:
            self.session.close()
            raise
        settings = self.layout.settings
        self.get_logger().info(
            f"zenoh_bridge ready ({settings.mode}; listen {list(settings.listen)}, connect "
            f"{list(settings.connect)}): exports {self.layout.exports}, imports "
            f"{self.layout.imports}, serves {self.layout.served_key}, grounds over "
            f"{self.layout.remote_grounding_key}")

    # --- declarations -----------------------------------------------------------------------

    def _declare(self) -> None:
        layout, session = self.layout, self.session
        for topic, key in layout.exports.items():
            publisher = session.declare_publisher(
                key, encoding=cdr_encoding(CROSSING_TOPICS[topic]))
            self._declared.append(publisher)
            self.create_subscription(MESSAGE_TYPES[topic], topic, self._exporter(topic, publisher),
                                     STREAM_QOS, raw=True, callback_group=self._group)
        for topic, key in layout.imports.items():
            ros_publisher = self.create_publisher(MESSAGE_TYPES[topic], topic, STREAM_QOS)
            self._declared.append(session.declare_subscriber(
                key, self._importer(topic, ros_publisher), allowed_origin=zenoh.Locality.REMOTE))
        if layout.served_key is not None:
            self._ground_client = self.create_client(
                GroundCommand, GROUND_COMMAND_SERVICE, callback_group=self._group)
            self._declared.append(session.declare_queryable(
                layout.served_key, lambda query: self._pool.submit(self._answer, query),
                complete=True, allowed_origin=zenoh.Locality.REMOTE))
        if layout.remote_grounding_key is not None:
            self._grounded = self.create_publisher(GroundedLTL, GROUNDED_LTL_TOPIC, STREAM_QOS)
            self.create_subscription(String, NL_COMMAND_TOPIC, self._on_nl_command, STREAM_QOS,
                                     callback_group=self._group)
            self.create_service(GroundCommand, GROUND_COMMAND_SERVICE, self._on_ground_command,
                                callback_group=self._group)
        self._declared.append(session.liveliness().declare_token(layout.liveliness_key))
        self._declared.append(session.liveliness().declare_subscriber(
            "lang2ltl2/**", self._on_liveliness, history=True))

    # --- ROS -> zenoh and zenoh -> ROS --------------------------------------------------------

    def _exporter(self, topic: str, publisher: Any) -> Callable[[bytes], None]:
        return lambda data: self._export(topic, publisher, data)

    def _importer(self, topic: str, publisher: Any) -> Callable[[Any], None]:
        return lambda sample: self._import(topic, publisher, sample)

    def _export(self, topic: str, publisher: Any, data: bytes) -> None:
        try:
            check_payload_size(data, self._limit, f"a {topic} message")
        except ZenohBridgeError as error:
            self.get_logger().warning(f"not sent over zenoh: {error}")
            return
        publisher.put(data)

    def _import(self, topic: str, publisher: Any, sample: Any) -> None:
        key = str(sample.key_expr)
        payload = sample.payload.to_bytes()
        try:
            check_payload_size(payload, self._limit, f"a {topic} payload on {key}")
            message = deserialize_message(payload, MESSAGE_TYPES[topic])
        except ZenohBridgeError as error:
            self.get_logger().warning(f"refused: {error}")
            return
        except Exception as error:  # noqa: BLE001 - malformed bytes from a peer, keep running
            self.get_logger().warning(
                f"refused a payload of {len(payload)} bytes on {key}: not a CDR "
                f"{CROSSING_TOPICS[topic]} ({error}); send what serialize_message gives")
            return
        publisher.publish(message)

    def _on_liveliness(self, sample: Any) -> None:
        key = str(sample.key_expr)
        if key == self.layout.liveliness_key:
            return
        joined = sample.kind == zenoh.SampleKind.PUT
        if key == self.layout.remote_liveliness_key:
            if joined:
                self.get_logger().info(f"grounding server {key} is connected")
            else:
                self.get_logger().warning(
                    f"grounding server {key} went away; commands are answered with an error "
                    "until it comes back (the link is re-established by itself)")
            return
        self.get_logger().info(f"zenoh bridge {key} {'joined' if joined else 'left'}")

    # --- serving ground_command over zenoh ----------------------------------------------------

    def _answer(self, query: Any) -> None:
        """Answer one zenoh query with the local ground_command service (a pool thread)."""
        try:
            payload = query.payload.to_bytes() if query.payload is not None else b""
            check_payload_size(payload, self._limit, "the ground_command request")
            if not payload:
                raise ValueError("the query has no payload; send a CDR "
                                 "lang2ltl2_msgs/srv/GroundCommand_Request")
            try:
                request = deserialize_message(payload, GroundCommand.Request)
            except Exception as error:  # noqa: BLE001 - malformed bytes from a peer
                raise ValueError(f"the query payload is not a CDR GroundCommand request "
                                 f"({error})") from None
            response = self._call_local(request)
            answer = serialize_message(response)
            check_payload_size(answer, self._limit, "the ground_command answer")
            query.reply(query.key_expr, answer, encoding=cdr_encoding(GROUND_RESPONSE_TYPE))
        except (ZenohBridgeError, ValueError) as error:
            self.get_logger().warning(f"ground_command query refused: {error}")
            query.reply_err(str(error))
        except Exception as error:  # noqa: BLE001 - a node answers, never dies
            self.get_logger().error(f"internal error answering a query: {error!r}")
            query.reply_err(f"internal error in the bridge ({type(error).__name__}: {error})")
        finally:
            query.drop()

    def _call_local(self, request: GroundCommand.Request) -> GroundCommand.Response:
        client = self._ground_client
        served = self.resolve_service_name(GROUND_COMMAND_SERVICE)
        if not client.service_is_ready():
            raise ZenohBridgeError(
                f"{served} has no server in the bridge's ROS graph; start the grounding nodes "
                "('make up')")
        future = client.call_async(request)
        done = threading.Event()
        future.add_done_callback(lambda _future: done.set())
        if not done.wait(self.config.query_timeout_s) or future.result() is None:
            future.cancel()
            raise ZenohBridgeError(
                f"{served} did not answer within {self.config.query_timeout_s:.0f} s")
        return future.result()

    # --- grounding through another graph ------------------------------------------------------

    def _ground_remote(self, command: str) -> GroundCommand.Response:
        """Ground over zenoh; a failure becomes an answer with its reason (never raises)."""
        key = self.layout.remote_grounding_key
        assert key is not None
        stamp = self.get_clock().now().to_msg()
        try:
            data = ground_command_query(
                self.session, key, serialize_message(GroundCommand.Request(command=command)),
                self.config.query_timeout_s, self._limit)
            return deserialize_message(data, GroundCommand.Response)
        except ZenohBridgeError as error:
            reason = str(error)
        except Exception as error:  # noqa: BLE001 - malformed answer from a peer
            reason = f"the answer on {key} is not a CDR GroundCommand response ({error})"
        self.get_logger().warning(f"cannot ground {command[:80]!r}: {reason}")
        return failed_response(command, reason, stamp)

    def _on_nl_command(self, message: String) -> None:
        with self._lock:
            sequence = next(self._sequence)
            self._latest_sequence = sequence
        result = self._ground_remote(message.data).result
        result.command = message.data
        result.sequence = sequence
        with self._lock:
            latest = self._latest_sequence
        if latest != sequence:
            result.superseded = True
            result.success = False
            result.error = (f"superseded: command #{latest} arrived before this one was "
                            "grounded; only the newest command is executed")
        self._grounded.publish(result)

    def _on_ground_command(self, request: GroundCommand.Request,
                           response: GroundCommand.Response) -> GroundCommand.Response:
        answer = self._ground_remote(request.command)
        response.success, response.error, response.result = (
            answer.success, answer.error, answer.result)
        return response

    def destroy_node(self) -> None:
        """Undeclare everything, close the zenoh session, then destroy the ROS node."""
        self._pool.shutdown(wait=False, cancel_futures=True)
        if not self.session.is_closed():
            self.session.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Run the zenoh_bridge node under a MultiThreadedExecutor."""
    rclpy.init(args=args)
    try:
        node = ZenohBridgeNode()
    except (ZenohBridgeError, ValueError, zenoh.ZError) as error:
        rclpy.logging.get_logger("zenoh_bridge").error(f"cannot start: {error}")
        rclpy.try_shutdown()
        raise SystemExit(2) from None
    spin_until_shutdown(node, MultiThreadedExecutor(num_threads=node.config.executor_threads))


if __name__ == "__main__":
    main()
