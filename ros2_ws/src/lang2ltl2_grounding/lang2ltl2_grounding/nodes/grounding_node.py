"""The ``grounding`` node: the orchestrator of the Lang2LTL-2 node graph.

Serves ``ground_command`` and grounds every ``nl_command`` message with the same core
function as the ``lang2ltl2 ground`` command, :meth:`GroundingPipeline.ground_async
<lang2ltl2_grounding.core.pipeline.GroundingPipeline.ground_async>`, whose steps here are
calls of the module nodes' services: ``srer`` (SRER + lifting), ``lt`` (lifted translation),
``reg`` (referring expression grounding, one batch per command) and ``spg`` (spatial
predicate grounding). The node only converts messages (``conversions.py``); the result,
success or failure, is published on ``grounded_ltl``, a failure with its reason. Every name
is relative (``lang2ltl2_grounding.names``), so the graph runs under a namespace.

Every grounding runs as a coroutine on the node's asyncio loop (a thread of its own,
``lang2ltl2_ros.asyncio_bridge``): the pipeline awaits the step adapters, which await the
module services' answers. The services' clients sit on a hidden node spun by its own
single-threaded executor, and each answer wakes its coroutine through asyncio, never through
rclpy's task polling (which, in Jazzy's rclpy 7.1.6, can leave an answered coroutine waiting
for an unrelated wake-up: the cause of the graph's former second-long latency tail). The
``ground_command`` callback awaits its grounding with ``EventLoopThread.result_for_rclpy``,
which wakes the node's executor until that callback has resumed.

The latest command wins: ``nl_command`` messages are numbered in arrival order (from 1; the
subscription's callback is mutually exclusive and only numbers the command and hands its
grounding to the loop, so commands are numbered in the order they were taken). Each is answered
on ``grounded_ltl`` with its ``sequence``; a result whose command was overtaken by a newer one
before it was answered is published with ``superseded`` true and success false, and the
planner and the base never execute it. Every command ends in a published result or failure:
a module node that dies while answering fails the step within ``server_check_period_s``, and
one respawned before discovery dropped the dead process gets the request again
(``ModuleService``).
"""

from __future__ import annotations

import asyncio
import threading
import time
from collections.abc import Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field, replace
from typing import Any

import rclpy
from geometry_msgs.msg import PoseStamped
from lang2ltl2_msgs.msg import GroundedLTL
from lang2ltl2_msgs.msg import SemanticMap as SemanticMapMsg
from lang2ltl2_msgs.srv import (
    GroundCommand,
    GroundReferringExpressions,
    GroundSpatialPredicate,
    RecognizeSpatialReferences,
    TranslateLifted,
)
from lang2ltl2_ros.asyncio_bridge import EventLoopThread, asyncio_future
from lang2ltl2_ros.parameters import declare_config, describe
from lang2ltl2_ros.qos import MAP_QOS, POSE_QOS, STREAM_QOS
from lang2ltl2_ros.spinning import spin_until_shutdown, spinning
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.client import Client
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import String

from lang2ltl2_grounding.conversions import (
    grounded_ltl_msg,
    grounding_from_msg,
    lifted_command_from_response,
    rank_request,
    ranked_candidates_from_response,
    recognize_request,
    robot_xy_from_pose,
    spg_request,
    translate_request,
    translation_from_response,
)
from lang2ltl2_grounding.core.acceptance import names_with_symbols
from lang2ltl2_grounding.core.errors import GroundingError
from lang2ltl2_grounding.core.pipeline import DEFAULT_AMBIGUITY_MARGIN, GroundingPipeline
from lang2ltl2_grounding.core.types import (
    Candidate,
    LiftedCommand,
    SpatialPredicate,
    SymbolGrounding,
    Translation,
)
from lang2ltl2_grounding.names import (
    GROUND_COMMAND_SERVICE,
    GROUNDED_LTL_TOPIC,
    LT_SERVICE,
    MAP_TOPIC,
    NL_COMMAND_TOPIC,
    REG_SERVICE,
    ROBOT_POSE_TOPIC,
    SPG_SERVICE,
    SRER_SERVICE,
)
from lang2ltl2_grounding.parameters import AcceptanceParameters


@dataclass(frozen=True)
class GroundingConfig(AcceptanceParameters):
    """Parameters of the grounding node, read once at start (and when it accepts a command)."""

    srer_service: str = field(default=SRER_SERVICE, metadata=describe(
        "the srer node's service (SRER + lifting), relative to the graph's namespace"))
    lt_service: str = field(default=LT_SERVICE, metadata=describe(
        "the lt node's service (lifted translation)"))
    reg_service: str = field(default=REG_SERVICE, metadata=describe(
        "the reg node's service (referring expression grounding)"))
    spg_service: str = field(default=SPG_SERVICE, metadata=describe(
        "the spg node's service (spatial predicate grounding)"))
    service_timeout_s: float = field(default=30.0, metadata=describe(
        "seconds to wait for each module node's answer"))
    top_k: int = field(default=10, metadata=describe(
        "landmark candidates kept per phrase (paper: 10)"))
    executor_threads: int = field(default=4, metadata=describe(
        "threads of the node's MultiThreadedExecutor"))
    server_check_period_s: float = field(default=0.5, metadata=describe(
        "how often a pending module call checks that its node is still running (a node that "
        "died fails the step at once instead of after service_timeout_s)"))
    ambiguity_margin: float = field(default=DEFAULT_AMBIGUITY_MARGIN, metadata=describe(
        "candidates scoring within this of a symbol's chosen landmark are listed as its "
        "alternatives (SymbolGrounding.alternatives: 'which cafe?'); 0: exact ties only"))


#: The hidden node (a leading underscore) holding the module services' clients and the robot
#: pose subscription, spun by a single-threaded executor of its own.
IO_NODE = "_grounding_io"
STOPPED_WHILE_GROUNDING = ("the grounding node stopped while grounding this command; send it "
                           "again once the node is back")


class StepError(Exception):
    """A module node answered with an error, or did not answer in time."""


class ModuleService:
    """One module node's service, awaited from a coroutine on the node's asyncio loop.

    Raises StepError when the service has no server, when its server goes away while the call
    is pending (checked every ``check_period_s``), when it does not answer within
    ``timeout_s``, or when it answers ``success: false`` (its error passed through).

    A server that dies and is respawned before discovery drops it leaves the service "ready"
    all along, while the request sent to the dead one is never answered; and a request sent
    just as a new server is discovered can miss it too. So each call also notes which server
    endpoints it was sent to (the GIDs of the request topic's readers, where the middleware
    names that topic ``rq/<service>Request`` as Fast DDS does); when that set changes while the
    call waits, the request is sent again, and a request sent again is sent once more if it
    is not answered within ``RESEND_SETTLE_S`` (the new server may not have matched it yet);
    at most ``RESENDS`` times in all. Every module service is a pure function of its request
    and the latched map, so a duplicate answer is harmless.

    The client is spun by an executor of its own (``GroundingNode``); its response reaches
    the waiting coroutine through ``lang2ltl2_ros.asyncio_bridge``, never by polling.
    """

    #: Sends of one request after its servers changed, before the step fails.
    RESENDS = 4
    #: How long a request sent again waits for its answer before it is sent once more.
    RESEND_SETTLE_S = 2.0

    def __init__(
        self,
        node: Node,
        client: Client,
        step: str,
        timeout_s: float,
        check_period_s: float = 0.5,
    ) -> None:
        self._node = node
        self._client = client
        self._step = step
        self._timeout_s = timeout_s
        self._check_period_s = min(check_period_s, timeout_s)
        self._served = node.resolve_service_name(client.srv_name)
        self._request_topic = f"rq{self._served}Request"

    def _servers(self) -> frozenset[tuple[int, ...]]:
        """Return the GIDs of the servers reading this service's requests (empty: unknown)."""
        try:
            infos = self._node.get_subscriptions_info_by_topic(
                self._request_topic, no_mangle=True)
        except (RuntimeError, ValueError):  # a middleware without this naming
            return frozenset()
        return frozenset(tuple(info.endpoint_gid) for info in infos)

    def _why_unanswered(self, servers: frozenset, deadline: float, sent_at: float,
                        settles: bool) -> str:
        """Why a pending request must stop waiting ("gone", "timeout", "replaced"), or ""."""
        now = time.monotonic()
        if not self._client.service_is_ready():
            return "gone"
        if now >= deadline:
            return "timeout"
        if servers and self._servers() not in (servers, frozenset()):
            return "replaced"
        if settles and now - sent_at >= self.RESEND_SETTLE_S:
            return "replaced"  # sent again, still unanswered: once more
        return ""

    async def call(self, request: Any) -> Any:
        """Return the module node's successful response to ``request``."""
        client = self._client
        if not client.service_is_ready():
            raise StepError(
                f"the {self._step} node is not running (service {self._served} has no "
                "server); start the whole graph with 'make up'")
        loop = asyncio.get_running_loop()
        deadline = time.monotonic() + self._timeout_s
        why = ""
        for resends_left in range(self.RESENDS, -1, -1):
            servers = self._servers()
            future = client.call_async(request)
            answer = asyncio_future(future, loop)
            sent_at = time.monotonic()
            # A request sent again, with sends left, is sent once more if it goes unanswered.
            settles = self.RESENDS > resends_left > 0
            why = ""
            while not why:
                wait_s = max(0.0, min(self._check_period_s, deadline - time.monotonic()))
                done, _ = await asyncio.wait({answer}, timeout=wait_s)
                if done:
                    break
                why = self._why_unanswered(servers, deadline, sent_at, settles)
            if not why:
                break
            future.cancel()  # its done callback drops the pending request from the client
            if why != "replaced" or not resends_left:
                break
            self._node.get_logger().warning(
                f"the {self._step} node's server changed while answering (restarted?); "
                "sending the request again")
        if why in ("gone", "replaced"):
            raise StepError(
                f"the {self._step} node stopped while answering (its service "
                f"{self._served} lost its server); send the command again once the node is "
                "back")
        response = None if why or answer.cancelled() else answer.result()
        if response is None:
            raise StepError(
                f"the {self._step} node did not answer within {self._timeout_s:.0f} s; "
                "check its log, or raise the service_timeout_s parameter")
        if hasattr(response, "success") and not response.success:
            raise StepError(response.error or f"the {self._step} step failed without a reason")
        return response


class ModuleNodeSteps:
    """The pipeline's four steps as calls of the module nodes (message conversion only).

    ``recognize``, ``translate``, ``rank_many`` and ``ground_predicate`` have the core step
    protocols' signatures and are coroutines, which ``GroundingPipeline.ground_async`` awaits.
    """

    def __init__(
        self, srer: ModuleService, lt: ModuleService, reg: ModuleService, spg: ModuleService
    ) -> None:
        self._srer, self._lt, self._reg, self._spg = srer, lt, reg, spg

    async def recognize(self, command: str) -> LiftedCommand:
        """SRER + lifting by the srer node."""
        response = await self._srer.call(recognize_request(command))
        return lifted_command_from_response(command, response)

    async def translate(self, lifted_command: str) -> Translation:
        """Lifted translation by the lt node."""
        return translation_from_response(await self._lt.call(translate_request(lifted_command)))

    async def rank_many(
        self, expressions: Sequence[str], top_k: int = 10
    ) -> list[list[Candidate]]:
        """Every phrase of a command ranked by the reg node in one request."""
        response = await self._reg.call(rank_request(expressions, top_k))
        return ranked_candidates_from_response(response)

    async def ground_predicate(
        self,
        predicate: SpatialPredicate,
        figure_candidates: Sequence[Candidate],
        ground_candidates: Sequence[Sequence[Candidate]],
        robot_xy: tuple[float, float],
    ) -> SymbolGrounding:
        """Spatial predicate grounding by the spg node."""
        request = spg_request(predicate, figure_candidates, ground_candidates, robot_xy)
        return grounding_from_msg((await self._spg.call(request)).grounding)


class GroundingNode(Node):
    """Grounds commands with the core pipeline over the module nodes' services."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__("grounding", **node_options)
        self.config = declare_config(self, GroundingConfig)
        self._requests_group = ReentrantCallbackGroup()
        self._state_group = MutuallyExclusiveCallbackGroup()
        # The module services' clients and the pose stream live on a hidden node spun by a
        # single-threaded executor in a thread of its own. A MultiThreadedExecutor woken by
        # each message of a 20 Hz pose stream delayed the module answers of the same process
        # by up to seconds (p99/p50 of /ground_command 20-36; 2.1 with the pose moved here).
        self._io_node = Node(
            IO_NODE, context=self.context, namespace=self.get_namespace(),
            use_global_arguments=False, start_parameter_services=False, enable_rosout=False)
        self._srer, self._lt, self._reg, self._spg = (
            self._io_node.create_client(kind, self.resolve_service_name(name))
            for kind, name in (
                (RecognizeSpatialReferences, self.config.srer_service),
                (TranslateLifted, self.config.lt_service),
                (GroundReferringExpressions, self.config.reg_service),
                (GroundSpatialPredicate, self.config.spg_service)))
        steps = ModuleNodeSteps(*(
            ModuleService(self, client, step, self.config.service_timeout_s,
                          self.config.server_check_period_s)
            for client, step in (
                (self._srer, "srer"), (self._lt, "lt"), (self._reg, "reg"), (self._spg, "spg"))
        ))
        self._pipeline = GroundingPipeline(
            recognizer=steps, translator=steps, ranker=steps, grounder=steps.ground_predicate,
            top_k=self.config.top_k, acceptance=self.config.acceptance_policy(),
            ambiguity_margin=self.config.ambiguity_margin)
        self._background = ExitStack()  # unwound by destroy_node, last in first out
        self._background.callback(self._io_node.destroy_node)
        io_executor = SingleThreadedExecutor(context=self.context)
        io_executor.add_node(self._io_node)
        self._background.enter_context(spinning(io_executor))
        self._loop = EventLoopThread("grounding")
        self._background.callback(self._loop.close)
        self._robot_xy = (0.0, 0.0)
        self._map_name = ""
        self._symbol_names: tuple[str, ...] = ()
        #: nl_command sequence numbers: the last one given, and the newest command's.
        self._sequence_lock = threading.Lock()
        self._last_sequence = 0
        self._commands_group = MutuallyExclusiveCallbackGroup()
        self.create_subscription(
            SemanticMapMsg, MAP_TOPIC, self._on_map, MAP_QOS, callback_group=self._state_group)
        self._io_node.create_subscription(
            PoseStamped, self.resolve_topic_name(ROBOT_POSE_TOPIC), self._on_pose, POSE_QOS)
        self._publisher = self.create_publisher(GroundedLTL, GROUNDED_LTL_TOPIC, STREAM_QOS)
        commands = self.create_subscription(
            String, NL_COMMAND_TOPIC, self._on_command, STREAM_QOS,
            callback_group=self._commands_group)
        self.create_service(
            GroundCommand, GROUND_COMMAND_SERVICE, self._on_ground_command,
            callback_group=self._requests_group)
        self.get_logger().info(
            f"grounding ready: {self.resolve_service_name(GROUND_COMMAND_SERVICE)}, "
            f"{commands.topic_name} -> {self._publisher.topic_name}")

    def _on_map(self, message: SemanticMapMsg) -> None:
        self._map_name = message.name
        self._symbol_names = names_with_symbols(landmark.name for landmark in message.landmarks)

    def _on_pose(self, message: PoseStamped) -> None:
        self._robot_xy = robot_xy_from_pose(message)

    async def _on_ground_command(
        self, request: GroundCommand.Request, response: GroundCommand.Response
    ) -> GroundCommand.Response:
        executor = self.executor
        try:
            if executor is None:  # not spun: nothing could take the answer
                raise RuntimeError("not spun")
            message = await self._loop.result_for_rclpy(self.ground(request.command), executor)
        except (asyncio.CancelledError, RuntimeError):
            message = self._failure(request.command, STOPPED_WHILE_GROUNDING)
        response.success = message.success
        response.error = message.error
        response.result = message
        return response

    def _on_command(self, message: String) -> None:
        # Mutually exclusive and quick: commands are numbered in the order they were taken;
        # the grounding itself runs on the loop, so commands are grounded side by side.
        with self._sequence_lock:
            self._last_sequence += 1
            sequence = self._last_sequence
        try:
            self._loop.submit(self._ground_command_message(message.data, sequence))
        except RuntimeError:  # the node is being destroyed
            self._publish_result(self._failure(message.data, STOPPED_WHILE_GROUNDING), sequence)

    async def _ground_command_message(self, command: str, sequence: int) -> None:
        result: GroundedLTL | None = None
        try:
            result = await self.ground(command)  # never raises
        finally:
            if result is None:  # cancelled mid-way (the node is being destroyed)
                result = self._failure(command, STOPPED_WHILE_GROUNDING)
            self._publish_result(result, sequence)

    @property
    def last_sequence(self) -> int:
        """The sequence number given to the newest nl_command (0 before the first)."""
        with self._sequence_lock:
            return self._last_sequence

    def _publish_result(self, result: GroundedLTL, sequence: int) -> None:
        """Publish the answer to command ``sequence``, superseded when a newer one came."""
        newest = self.last_sequence
        result.sequence = sequence
        if sequence < newest:
            result.superseded = True
            result.success = False
            result.error = (
                f"superseded: command #{newest} arrived before this one (#{sequence}) was "
                "answered; only the latest command is executed")
            self.get_logger().info(
                f"command #{sequence} {result.command[:80]!r} superseded by #{newest}")
        self._publisher.publish(result)

    def _failure(self, command: str, error: str) -> GroundedLTL:
        return grounded_ltl_msg(None, command=command, error=error,
                                stamp=self.get_clock().now().to_msg())

    def destroy_node(self) -> None:
        """Stop the loop (pending groundings end in a published failure), then the clients."""
        self._background.close()
        super().destroy_node()

    async def ground(self, command: str) -> GroundedLTL:
        """Ground one command through the module nodes; never raises."""
        stamp = self.get_clock().now().to_msg()
        pipeline = replace(self._pipeline, map_name=self._map_name,
                           symbol_names=self._symbol_names)
        try:
            result = await pipeline.ground_async(command, self._robot_xy)
        except (GroundingError, StepError) as error:
            self.get_logger().warning(f"cannot ground {command[:80]!r}: {error}")
            return grounded_ltl_msg(None, command=command, error=str(error), stamp=stamp,
                                    weakest_part=getattr(error, "weakest_part", ""))
        except Exception as error:  # noqa: BLE001 - a node must answer, never die
            self.get_logger().error(f"internal error grounding {command[:80]!r}: {error!r}")
            return grounded_ltl_msg(
                None, command=command, stamp=stamp,
                error=f"internal error while grounding ({type(error).__name__}: {error}); "
                      "the node keeps running, please report this command")
        timings = ", ".join(f"{step} {ms:.0f}" for step, ms in result.timings_ms.items())
        self.get_logger().info(f"grounded {result.command!r} -> {result.ltl} (ms: {timings})")
        return grounded_ltl_msg(result, command=command, stamp=stamp)


def main(args: list[str] | None = None) -> None:
    """Run the grounding node under a MultiThreadedExecutor."""
    rclpy.init(args=args)
    node = GroundingNode()
    spin_until_shutdown(node, MultiThreadedExecutor(num_threads=node.config.executor_threads))


if __name__ == "__main__":
    main()
