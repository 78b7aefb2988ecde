"""The ``lt`` node: lifted translation as the service ``~/translate`` (``<ns>/lt/translate``).

Service ``~/translate`` (lang2ltl2_msgs/srv/TranslateLifted): ``lifted_command`` ->
``success``, ``error``, ``lifted_ltl`` (Spot infix over a b c d h), ``confidence``.

Parameters: ``backend`` ("embedded": the shipped seq2seq ensemble, offline; "remote": an
OpenAI-compatible chat API with retrieval-augmented prompting), ``model_dir`` (embedded; empty:
the shipped weights), ``min_confidence`` and ``beam_size`` (embedded), ``base_url``,
``model``, ``api_key_env``, ``timeout_s``, ``max_retries`` (remote), ``torch_threads``. A bad
command is answered with ``success: false`` and a sentence saying what to change; the node never
dies on a request.

Torch threads: the node sets its process to ``torch_threads`` intra-op threads (1) before the
model loads. Torch's default is one per core, and its OpenMP threads wait for each other at
every operation: on a CPU shared with the graph's other processes one descheduled thread stalls
the whole decode, which made the graph's p99 latency 2.2 s against a p50 of 0.1 s (issue 22).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import rclpy
from lang2ltl2_msgs.srv import TranslateLifted
from lang2ltl2_ros.parameters import declare_config, describe
from lang2ltl2_ros.spinning import spin_until_shutdown
from rclpy.node import Node

from lang2ltl2_grounding.core.embeddings import limit_cpu_threads
from lang2ltl2_grounding.core.errors import GroundingError
from lang2ltl2_grounding.core.lt.translator import (
    DEFAULT_BEAM_SIZE,
    DEFAULT_MIN_CONFIDENCE,
    make_translator,
)
from lang2ltl2_grounding.names import LT_SERVE
from lang2ltl2_grounding.parameters import BackendParameters

__all__ = ["LtConfig", "LtNode", "main"]


@dataclass(frozen=True)
class LtConfig(BackendParameters):
    """Parameters of the lt node, read once at start.

    Backend: the shipped seq2seq ensemble, or a retrieval-prompted chat model.
    """

    model_dir: str = field(default="", metadata=describe(
        "embedded: folder holding the weights; empty: the shipped ones"))
    min_confidence: float = field(default=DEFAULT_MIN_CONFIDENCE, metadata=describe(
        "embedded: refuse translations below this mean token probability"))
    beam_size: int = field(default=DEFAULT_BEAM_SIZE, metadata=describe(
        "embedded: beams of the constrained search (1: greedy)"))
    torch_threads: int = field(default=1, metadata=describe(
        "embedded: torch CPU threads of this process (1: no stalls on a shared CPU; "
        "0: torch's default, one per core)"))


class LtNode(Node):
    """Serves ``~/translate`` (lang2ltl2_msgs/srv/TranslateLifted)."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__("lt", **node_options)
        self.config = declare_config(self, LtConfig)
        if self.config.torch_threads < 0:
            raise ValueError(f"torch_threads must be 0 or more, got {self.config.torch_threads}")
        if self.config.torch_threads and self.config.backend != "remote":
            limit_cpu_threads(self.config.torch_threads)
        if self.config.backend == "remote":
            options = self.config.remote_options()
        else:
            options = {"min_confidence": self.config.min_confidence,
                       "beam_size": self.config.beam_size}
            if self.config.model_dir:
                options["model_dir"] = self.config.model_dir
        self.translator = make_translator(self.config.backend, **options)
        self.create_service(TranslateLifted, LT_SERVE, self._on_translate)
        served = self.resolve_service_name(LT_SERVE)
        self.get_logger().info(f"lt ready ({self.config.backend}): {served}")

    def _on_translate(
        self,
        request: TranslateLifted.Request,
        response: TranslateLifted.Response,
    ) -> TranslateLifted.Response:
        try:
            translation = self.translator.translate(request.lifted_command)
        except GroundingError as error:
            response.success = False
            response.error = str(error)
            return response
        except Exception as error:  # noqa: BLE001 - a node never dies on one request
            self.get_logger().error(
                f"lt failed on {request.lifted_command[:80]!r}: {error!r}")
            response.success = False
            response.error = f"internal error in lt ({type(error).__name__}: {error})"
            return response
        if translation.parts:  # how the formula was put together (--log-level lt:=debug)
            self.get_logger().debug(
                f"{request.lifted_command[:80]!r} read in parts: {list(translation.parts)}")
        response.success = True
        response.error = ""
        response.lifted_ltl = translation.lifted_ltl
        response.confidence = float(translation.confidence)
        return response


def main(args: list[str] | None = None) -> None:
    """Run the lt node until Ctrl-C or shutdown."""
    rclpy.init(args=args)
    spin_until_shutdown(LtNode())


if __name__ == "__main__":
    main()
