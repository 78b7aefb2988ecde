"""SRER + lifting: find the referring expressions of a command, parse and lift them.

    >>> recognizer = make_recognizer("embedded")
    >>> lifted = recognizer.recognize("visit the red car to the right of the bakery")
    >>> lifted.lifted_command, lifted.predicates[0].relation
    ('visit a', 'right of')

Backends: ``"embedded"`` (a BiGRU role tagger trained by this project, committed under
``models/srer/``, CPU, offline: it marks each expression and its figure / relation / ground
words, :mod:`.roles`) and ``"remote"`` (an OpenAI-compatible chat model). Both share lifting
(:mod:`.lifting`); the deterministic relation parser (:mod:`.parser`) reads expressions that
come without their parts.
Importing this package does not import torch; loading the embedded model does.
"""

from __future__ import annotations

from typing import Any

from lang2ltl2_grounding.core.srer.embedded import EmbeddedSpatialReferenceRecognizer
from lang2ltl2_grounding.core.srer.lifting import MAX_COMMAND_CHARACTERS, lift, validate_command
from lang2ltl2_grounding.core.srer.parser import ParsedExpression, parse_expression
from lang2ltl2_grounding.core.srer.remote import RemoteSpatialReferenceRecognizer
from lang2ltl2_grounding.core.types import LiftedCommand

__all__ = [
    "MAX_COMMAND_CHARACTERS",
    "EmbeddedSpatialReferenceRecognizer",
    "ParsedExpression",
    "RemoteSpatialReferenceRecognizer",
    "SpatialReferenceRecognizer",
    "lift",
    "make_recognizer",
    "parse_expression",
    "recognize",
    "validate_command",
]

#: Either backend: anything with ``recognize(command) -> LiftedCommand``.
SpatialReferenceRecognizer = EmbeddedSpatialReferenceRecognizer | RemoteSpatialReferenceRecognizer


def make_recognizer(backend: str = "embedded", **options: Any) -> SpatialReferenceRecognizer:
    """Return a recognizer: ``"embedded"`` or ``"remote"``.

    Embedded options: ``model_path``, ``threads``, ``embedder``; remote options: ``base_url``,
    ``model``, ``api_key_env``, ``timeout_s``, ``max_retries``, ``backoff_s``. Options that
    belong to the other backend are ignored.
    """
    if backend == "embedded":
        allowed = {"model_path", "threads", "tagger", "embedder"}
        return EmbeddedSpatialReferenceRecognizer(
            **{k: v for k, v in options.items() if k in allowed}
        )
    if backend == "remote":
        allowed = {"base_url", "model", "api_key_env", "timeout_s", "max_retries", "backoff_s",
                   "client"}
        return RemoteSpatialReferenceRecognizer(
            **{k: v for k, v in options.items() if k in allowed}
        )
    raise ValueError(f"unknown SRER backend {backend!r}; use 'embedded' or 'remote'")


def recognize(command: str) -> LiftedCommand:
    """Recognize with a process-wide embedded recognizer (loaded on first use)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = EmbeddedSpatialReferenceRecognizer()
    return _DEFAULT.recognize(command)


_DEFAULT: EmbeddedSpatialReferenceRecognizer | None = None
