"""The ``srer`` node: SRER + lifting as the service ``~/recognize`` (``<ns>/srer/recognize``).

Parameters (``SrerConfig``; the package README's table): ``backend`` ("embedded": the committed
span tagger; "remote": an OpenAI-compatible chat model), ``model_dir`` and the shared remote
backend parameters. A bad command is answered with ``success: false`` and a sentence saying
what to change.

Subscribes the latched ``semantic_map``: its landmark names are the embedded tagger's
gazetteer (``core/srer/gazetteer.py``: a name of the map is never cut in two). Before a map
arrives, commands are tagged without one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import rclpy
from lang2ltl2_msgs.msg import SemanticMap as SemanticMapMsg
from lang2ltl2_msgs.srv import RecognizeSpatialReferences
from lang2ltl2_ros.parameters import declare_config, describe
from lang2ltl2_ros.qos import MAP_QOS
from lang2ltl2_ros.spinning import spin_until_shutdown
from rclpy.node import Node

from lang2ltl2_grounding.conversions import predicates_to_msg
from lang2ltl2_grounding.core.errors import GroundingError
from lang2ltl2_grounding.core.srer import make_recognizer
from lang2ltl2_grounding.names import MAP_TOPIC, SRER_SERVE
from lang2ltl2_grounding.parameters import BackendParameters

__all__ = ["TAGGER_FILE", "SrerConfig", "SrerNode", "main"]

#: The tagger's file name inside ``model_dir``.
TAGGER_FILE = "tagger.pt"


@dataclass(frozen=True)
class SrerConfig(BackendParameters):
    """Parameters of the srer node, read once at start.

    Backend: the shipped span tagger, or a chat model asked for the expressions.
    """

    model_dir: str = field(default="", metadata=describe(
        "embedded: folder holding tagger.pt; empty: the shipped model"))


class SrerNode(Node):
    """Serves ``~/recognize`` (lang2ltl2_msgs/srv/RecognizeSpatialReferences)."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__("srer", **node_options)
        self.config = declare_config(self, SrerConfig)
        options = self.config.remote_options()
        if self.config.model_dir:
            options["model_path"] = str(Path(self.config.model_dir) / TAGGER_FILE)
        self.recognizer = make_recognizer(self.config.backend, **options)
        self.create_subscription(SemanticMapMsg, MAP_TOPIC, self._on_map, MAP_QOS)
        self.create_service(RecognizeSpatialReferences, SRER_SERVE, self._on_recognize)
        served = self.resolve_service_name(SRER_SERVE)
        self.get_logger().info(f"srer ready ({self.config.backend}): {served}")

    def _on_map(self, message: SemanticMapMsg) -> None:
        names = [landmark.name for landmark in message.landmarks if landmark.name.strip()]
        self.recognizer.use_landmark_names(names)
        self.get_logger().info(f"map {message.name!r}: {len(names)} landmark names for SRER")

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
    spin_until_shutdown(SrerNode())


if __name__ == "__main__":
    main()
