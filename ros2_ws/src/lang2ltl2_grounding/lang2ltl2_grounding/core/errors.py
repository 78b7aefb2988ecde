"""Errors of the grounding core. Each message says what was wrong and what to do."""

from __future__ import annotations

__all__ = [
    "CommandRefusedError",
    "GroundingError",
    "InvalidCommandError",
    "ModelFileError",
    "NoLandmarkMatchError",
    "RemoteBackendError",
    "SpatialRelationError",
    "TranslationError",
    "UnsupportedCommandError",
]


class GroundingError(Exception):
    """Base class of every error raised by lang2ltl2_grounding.core."""


class InvalidCommandError(GroundingError, ValueError):
    """The command itself is unusable (empty, too long, not text)."""


class UnsupportedCommandError(GroundingError):
    """The command is valid text but asks for something the system does not support yet."""


class TranslationError(GroundingError):
    """Lifted translation could not produce a trustworthy formula."""


class NoLandmarkMatchError(GroundingError):
    """No landmark of the map matches a referring expression well enough."""


class SpatialRelationError(GroundingError):
    """No candidate pair satisfies a spatial relation geometrically."""


class RemoteBackendError(GroundingError):
    """A remote (OpenAI-compatible) backend failed: network, HTTP status, or a bad answer."""


class ModelFileError(GroundingError):
    """A shipped model file is missing, corrupt, or does not match its checksum."""


class CommandRefusedError(GroundingError):
    """A part of the command's grounding is too weak to stand behind (core/acceptance.py).

    ``weakest_part`` names that part ("task", "translation", "grounding of 'the cafe'", ...);
    ``confidence`` is its confidence (0 when the part has none, as a command without a verb).
    """

    def __init__(self, message: str, weakest_part: str = "", confidence: float = 0.0) -> None:
        super().__init__(message)
        self.weakest_part = weakest_part
        self.confidence = confidence
