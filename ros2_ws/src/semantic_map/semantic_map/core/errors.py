"""Errors of the semantic_map core. Each message names the input, the field and what to change."""

from __future__ import annotations

__all__ = ["MapBuildError", "MapError"]


class MapError(ValueError):
    """A map folder or file that cannot be used, with the file, the field and the reason.

    ``str(error)`` reads ``<path>: <field>: <reason>``; ``problems`` holds every problem found
    (the first one is the message), so a caller can list them all.
    """

    def __init__(self, path: str, field: str, reason: str, problems: list[str] | None = None):
        self.path = str(path)
        self.field = field
        self.reason = reason
        message = f"{self.path}: {field}: {reason}" if field else f"{self.path}: {reason}"
        self.problems = list(problems) if problems else [message]
        super().__init__(message)


class MapBuildError(ValueError):
    """A map builder or importer was given input it cannot turn into a map (says what to fix)."""
