"""The checks every command gets before any model sees it (SRER, the pipeline, the nodes)."""

from __future__ import annotations

from lang2ltl2_grounding.core.errors import InvalidCommandError

__all__ = ["MAX_COMMAND_CHARACTERS", "validate_command"]

#: Longest command accepted. Navigation commands are sentences; longer input is a mistake.
MAX_COMMAND_CHARACTERS = 2000


def validate_command(command: object) -> str:
    """Return the command with its whitespace squeezed, or raise InvalidCommandError."""
    if not isinstance(command, str):
        raise InvalidCommandError(
            f"the command must be text, got {type(command).__name__}; send a sentence such as "
            "'go to the bakery'"
        )
    if "\0" in command:
        raise InvalidCommandError(
            f"the command holds a NUL character (\\0) at position {command.index(chr(0))}; "
            "over ROS 2 or zenoh a string ends at its first NUL and the rest would be lost: "
            "remove it and send the command again"
        )
    text = " ".join(command.split())
    if not text:
        raise InvalidCommandError(
            "the command is empty; say where the robot should go, e.g. 'go to the bakery'"
        )
    if len(text) > MAX_COMMAND_CHARACTERS:
        raise InvalidCommandError(
            f"the command has {len(text)} characters, more than the limit of "
            f"{MAX_COMMAND_CHARACTERS}; send one navigation command of a sentence or two"
        )
    return text
