"""The ``grounding`` node: the orchestrator of the Lang2LTL-2 node graph.

Serves ``/ground_command`` and grounds every ``/nl_command`` message, calling the module
nodes in the paper's order: ``srer`` (SRER + lifting), ``lt`` (lifted translation), ``reg``
(referring expression grounding) and ``spg`` (spatial predicate grounding). The result,
success or failure, is published on ``/grounded_ltl``; a failure carries its reason.

Service callbacks are coroutines: they ``await`` the module services' futures, which are
answered in a separate reentrant callback group of a MultiThreadedExecutor, so no callback
ever blocks the executor waiting on another.
"""

from __future__ import annotations

from dataclasses import dataclass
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
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from semantic_map.qos import MAP_QOS, MAP_TOPIC
from std_msgs.msg import String

from lang2ltl2_grounding.conversions import (
    grounded_ltl_msg,
    predicates_from_msg,
    symbol_grounding_from_msg,
)
from lang2ltl2_grounding.core.errors import GroundingError
from lang2ltl2_grounding.core.pipeline import check_translation, ground_formula, validate_command
from lang2ltl2_grounding.core.types import GroundingResult, LiftedCommand, Translation
from lang2ltl2_grounding.qos import COMMAND_QOS, POSE_QOS


@dataclass(frozen=True)
class GroundingConfig:
    """Parameters of the grounding node, read once at start."""

    srer_service: str
    lt_service: str
    reg_service: str
    spg_service: str
    service_timeout_s: float
    top_k: int
    executor_threads: int


class StepError(Exception):
    """A module node answered with an error, or did not answer in time."""


class GroundingNode(Node):
    """Orchestrates SRER -> LT -> REG -> SPG over the module nodes' services."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__("grounding", **node_options)
        self.config = self._declare_parameters()
        self._clients_group = ReentrantCallbackGroup()
        self._requests_group = ReentrantCallbackGroup()
        self._state_group = MutuallyExclusiveCallbackGroup()
        self._srer = self.create_client(
            RecognizeSpatialReferences, self.config.srer_service,
            callback_group=self._clients_group)
        self._lt = self.create_client(
            TranslateLifted, self.config.lt_service, callback_group=self._clients_group)
        self._reg = self.create_client(
            GroundReferringExpressions, self.config.reg_service,
            callback_group=self._clients_group)
        self._spg = self.create_client(
            GroundSpatialPredicate, self.config.spg_service, callback_group=self._clients_group)
        self._robot_position = PoseStamped().pose.position
        self._map_name = ""
        self.create_subscription(
            SemanticMapMsg, MAP_TOPIC, self._on_map, MAP_QOS, callback_group=self._state_group)
        self.create_subscription(
            PoseStamped, "/robot_pose", self._on_pose, POSE_QOS, callback_group=self._state_group)
        self._publisher = self.create_publisher(GroundedLTL, "/grounded_ltl", COMMAND_QOS)
        self.create_subscription(
            String, "/nl_command", self._on_command, COMMAND_QOS,
            callback_group=self._requests_group)
        self.create_service(
            GroundCommand, "/ground_command", self._on_ground_command,
            callback_group=self._requests_group)
        self.get_logger().info("grounding ready: /ground_command, /nl_command -> /grounded_ltl")

    def _declare_parameters(self) -> GroundingConfig:
        def declare(name: str, default: Any, description: str) -> Any:
            return self.declare_parameter(
                name, default, ParameterDescriptor(description=description)).value

        return GroundingConfig(
            srer_service=declare("srer_service", "/srer/recognize", "SRER + lifting service"),
            lt_service=declare("lt_service", "/lt/translate", "lifted translation service"),
            reg_service=declare("reg_service", "/reg/ground", "referring expression grounding"),
            spg_service=declare("spg_service", "/spg/ground", "spatial predicate grounding"),
            service_timeout_s=float(declare(
                "service_timeout_s", 30.0, "seconds to wait for each module node's answer")),
            top_k=int(declare("top_k", 10, "landmark candidates kept per phrase (paper: 10)")),
            executor_threads=int(declare(
                "executor_threads", 4, "threads of the node's MultiThreadedExecutor")),
        )

    def _on_map(self, message: SemanticMapMsg) -> None:
        self._map_name = message.name

    def _on_pose(self, message: PoseStamped) -> None:
        self._robot_position = message.pose.position

    async def _on_ground_command(
        self, request: GroundCommand.Request, response: GroundCommand.Response
    ) -> GroundCommand.Response:
        message = await self.ground(request.command)
        response.success = message.success
        response.error = message.error
        response.result = message
        return response

    async def _on_command(self, message: String) -> None:
        result = await self.ground(message.data)
        self._publisher.publish(result)

    async def ground(self, command: str) -> GroundedLTL:
        """Ground one command through the module nodes; never raises."""
        stamp = self.get_clock().now().to_msg()
        try:
            result = await self._ground(command)
        except (GroundingError, StepError) as error:
            self.get_logger().warning(f"cannot ground {command[:80]!r}: {error}")
            return grounded_ltl_msg(None, command=command, error=str(error), stamp=stamp)
        except Exception as error:  # noqa: BLE001 - a node must answer, never die
            self.get_logger().error(f"internal error grounding {command[:80]!r}: {error!r}")
            return grounded_ltl_msg(
                None, command=command, stamp=stamp,
                error=f"internal error while grounding ({type(error).__name__}: {error}); "
                      "the node keeps running, please report this command")
        self.get_logger().info(f"grounded {result.command!r} -> {result.ltl}")
        return grounded_ltl_msg(result, command=command, stamp=stamp)

    async def _ground(self, command: str) -> GroundingResult:
        text = validate_command(command)
        srer = await self._call(
            self._srer, RecognizeSpatialReferences.Request(command=text), "srer")
        lifted = LiftedCommand(
            command=text, lifted_command=srer.lifted_command,
            predicates=tuple(predicates_from_msg(srer.predicates)))
        lt = await self._call(
            self._lt, TranslateLifted.Request(lifted_command=lifted.lifted_command), "lt")
        lifted_ltl = check_translation(lifted, Translation(lt.lifted_ltl, lt.confidence))

        phrases: list[str] = []
        for predicate in lifted.predicates:
            phrases.append(predicate.figure or predicate.expression)
            phrases.extend(predicate.grounds)
        reg = await self._call(
            self._reg,
            GroundReferringExpressions.Request(expressions=phrases, top_k=self.config.top_k),
            "reg")
        ranked = iter(reg.results)
        groundings = []
        for predicate, predicate_msg in zip(lifted.predicates, srer.predicates, strict=True):
            request = GroundSpatialPredicate.Request(predicate=predicate_msg)
            request.figure_candidates = next(ranked)
            request.ground_candidates = [next(ranked) for _ in predicate.grounds]
            request.robot_position = self._robot_position
            spg = await self._call(self._spg, request, "spg")
            groundings.append(symbol_grounding_from_msg(spg.grounding))
        return GroundingResult(
            command=text, lifted_command=lifted.lifted_command, lifted_ltl=lifted_ltl,
            ltl=ground_formula(lifted_ltl, groundings), predicates=lifted.predicates,
            groundings=tuple(groundings), map_name=self._map_name)

    async def _call(self, client: Any, request: Any, step: str) -> Any:
        """Call a module node's service; raise StepError with its error or on timeout."""
        if not client.service_is_ready():
            raise StepError(
                f"the {step} node is not running (service {client.srv_name} has no server); "
                "start the whole graph with 'make up'")
        future = client.call_async(request)
        timer = self.create_timer(
            self.config.service_timeout_s, future.cancel, callback_group=self._clients_group)
        try:
            response = await future
        finally:
            timer.cancel()
            self.destroy_timer(timer)
        if future.cancelled() or response is None:
            raise StepError(
                f"the {step} node did not answer within {self.config.service_timeout_s:.0f} s; "
                "check its log, or raise the service_timeout_s parameter")
        if hasattr(response, "success") and not response.success:
            raise StepError(response.error or f"the {step} step failed without a reason")
        return response


def main(args: list[str] | None = None) -> None:
    """Run the grounding node under a MultiThreadedExecutor."""
    rclpy.init(args=args)
    node = GroundingNode()
    executor = MultiThreadedExecutor(num_threads=node.config.executor_threads)
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
