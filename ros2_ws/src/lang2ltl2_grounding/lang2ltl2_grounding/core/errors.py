"""Errors of the grounding core. Each message says what was wrong and what to do."""

from __future__ import annotations

__all__ = [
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
