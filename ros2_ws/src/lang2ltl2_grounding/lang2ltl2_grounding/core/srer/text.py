"""Tokenization of commands with character offsets, shared by the tagger and the lifter."""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["TOKEN_PATTERN", "Token", "tokenize"]

#: A word (letters/digits, with inner apostrophes, hyphens, dots, ampersands) or one symbol.
TOKEN_PATTERN = r"\w+(?:['\u2019\-&.]\w+)*|[^\w\s]"
_TOKEN_RE = re.compile(TOKEN_PATTERN)


@dataclass(frozen=True)
class Token:
    """A token of a command and where it is: ``command[start:end] == text``."""

    text: str
    start: int
    end: int


def tokenize(command: str) -> list[Token]:
    """Return the tokens of ``command`` with their character offsets."""
    return [Token(m.group(0), m.start(), m.end()) for m in _TOKEN_RE.finditer(command)]
