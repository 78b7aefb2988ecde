"""The ``lt`` node: lifted translation as the service ``/lt/translate``.

Service ``/lt/translate`` (lang2ltl2_msgs/srv/TranslateLifted): ``lifted_command`` ->
``success``, ``error``, ``lifted_ltl`` (Spot infix over a b c d h), ``confidence``.

Parameters: ``backend`` ("embedded": the shipped seq2seq ensemble, offline; "remote": an
OpenAI-compatible chat API with retrieval-augmented prompting), ``model_dir`` (embedded; empty:
the shipped weights), ``min_confidence`` and ``beam_size`` (embedded), ``base_url``,
``model``, ``api_key_env``, ``timeout_s``, ``max_retries`` (remote). A bad command is answered
with ``success: false`` and a sentence saying what to change; the node never dies on a request.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import rclpy
from lang2ltl2_msgs.srv import TranslateLifted
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from lang2ltl2_grounding.core.errors import GroundingError
from lang2ltl2_grounding.core.lt.translator import (
    DEFAULT_BEAM_SIZE,
    DEFAULT_MIN_CONFIDENCE,
    make_translator,
)

__all__ = ["LtConfig", "LtNode", "main"]


@dataclass(frozen=True)
class LtConfig:
    """Parameters of the lt node, read once at start."""

    backend: str
    model_dir: str
    min_confidence: float
    beam_size: int
    base_url: str
    model: str
    api_key_env: str
    timeout_s: float
    max_retries: int


class LtNode(Node):
    """Serves ``/lt/translate`` (lang2ltl2_msgs/srv/TranslateLifted)."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__("lt", **node_options)
        self.config = self._declare_parameters()
        if self.config.backend == "remote":
            options: dict[str, Any] = {
                "base_url": self.config.base_url,
                "model": self.config.model,
                "api_key_env": self.config.api_key_env,
                "timeout_s": self.config.timeout_s,
                "max_retries": self.config.max_retries,
            }
        else:
            options = {"min_confidence": self.config.min_confidence,
                       "beam_size": self.config.beam_size}
            if self.config.model_dir:
                options["model_dir"] = self.config.model_dir
        self.translator = make_translator(self.config.backend, **options)
        self.create_service(TranslateLifted, "~/translate", self._on_translate)
        self.get_logger().info(f"lt ready ({self.config.backend}): /lt/translate")

    def _declare_parameters(self) -> LtConfig:
        def declare(name: str, default: Any, description: str) -> Any:
            return self.declare_parameter(
                name, default, ParameterDescriptor(description=description)).value

        return LtConfig(
            backend=declare("backend", "embedded", "'embedded' (shipped model) or 'remote'"),
            model_dir=declare("model_dir", "", "embedded weights folder; empty: the shipped one"),
            min_confidence=float(declare(
                "min_confidence", DEFAULT_MIN_CONFIDENCE,
                "embedded: refuse translations below this mean token probability")),
            beam_size=int(declare("beam_size", DEFAULT_BEAM_SIZE,
                                  "embedded: beams of the constrained search (1: greedy)")),
            base_url=declare("base_url", "",
                             "remote: OpenAI-compatible API root, e.g. http://127.0.0.1:8000/v1"),
            model=declare("model", "", "remote: chat model name"),
            api_key_env=declare("api_key_env", "OPENAI_API_KEY",
                                "remote: environment variable holding the API key"),
            timeout_s=float(declare("timeout_s", 30.0, "remote: request timeout in seconds")),
            max_retries=int(declare("max_retries", 3, "remote: retries with backoff")),
        )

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
    node = LtNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
