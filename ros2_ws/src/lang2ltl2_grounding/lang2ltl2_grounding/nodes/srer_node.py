"""The ``srer`` node: SRER + lifting as the service ``/srer/recognize``.

Parameters: ``backend`` ("embedded": the committed span tagger; "remote": an OpenAI-compatible
chat model), ``model_path`` (embedded; empty: the committed model), ``remote_base_url``,
``remote_model``, ``remote_api_key_env``, ``remote_timeout_s``, ``remote_max_retries``.
A bad command is answered with ``success: false`` and a sentence saying what to change.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import rclpy
from lang2ltl2_msgs.srv import RecognizeSpatialReferences
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from lang2ltl2_grounding.conversions import predicates_to_msg
from lang2ltl2_grounding.core.errors import GroundingError
from lang2ltl2_grounding.core.srer import make_recognizer

__all__ = ["SrerConfig", "SrerNode", "main"]


@dataclass(frozen=True)
class SrerConfig:
    """Parameters of the srer node, read once at start."""

    backend: str
    model_path: str
    remote_base_url: str
    remote_model: str
    remote_api_key_env: str
    remote_timeout_s: float
    remote_max_retries: int


class SrerNode(Node):
    """Serves ``/srer/recognize`` (lang2ltl2_msgs/srv/RecognizeSpatialReferences)."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__("srer", **node_options)
        self.config = self._declare_parameters()
        options: dict[str, Any] = {
            "base_url": self.config.remote_base_url,
            "model": self.config.remote_model,
            "api_key_env": self.config.remote_api_key_env,
            "timeout_s": self.config.remote_timeout_s,
            "max_retries": self.config.remote_max_retries,
        }
        if self.config.model_path:
            options["model_path"] = self.config.model_path
        self.recognizer = make_recognizer(self.config.backend, **options)
        self.create_service(RecognizeSpatialReferences, "~/recognize", self._on_recognize)
        self.get_logger().info(f"srer ready ({self.config.backend}): /srer/recognize")

    def _declare_parameters(self) -> SrerConfig:
        def declare(name: str, default: Any, description: str) -> Any:
            return self.declare_parameter(
                name, default, ParameterDescriptor(description=description)).value

        return SrerConfig(
            backend=declare("backend", "embedded", "'embedded' (span tagger) or 'remote'"),
            model_path=declare("model_path", "", "embedded tagger file; empty: the shipped one"),
            remote_base_url=declare("remote_base_url", "", "OpenAI-compatible API root (/v1)"),
            remote_model=declare("remote_model", "", "remote chat model name"),
            remote_api_key_env=declare(
                "remote_api_key_env", "OPENAI_API_KEY", "environment variable with the key"),
            remote_timeout_s=float(declare("remote_timeout_s", 30.0, "remote request timeout")),
            remote_max_retries=int(declare("remote_max_retries", 3, "remote retries, backoff")),
        )

    def _on_recognize(
        self,
        request: RecognizeSpatialReferences.Request,
        response: RecognizeSpatialReferences.Response,
    ) -> RecognizeSpatialReferences.Response:
        try:
            lifted = self.recognizer.recognize(request.command)
        except GroundingError as error:
            response.success = False
            response.error = str(error)
            return response
        except Exception as error:  # noqa: BLE001 - a node never dies on one request
            self.get_logger().error(f"srer failed on {request.command[:80]!r}: {error!r}")
            response.success = False
            response.error = f"internal error in srer ({type(error).__name__}: {error})"
            return response
        response.success = True
        response.error = ""
        response.lifted_command = lifted.lifted_command
        response.predicates = predicates_to_msg(lifted.predicates)
        return response


def main(args: list[str] | None = None) -> None:
    """Run the srer node until Ctrl-C or shutdown."""
    rclpy.init(args=args)
    node = SrerNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
