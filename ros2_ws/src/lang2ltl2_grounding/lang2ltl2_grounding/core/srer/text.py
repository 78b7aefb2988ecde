"""Tokenization of commands with character offsets, shared by the tagger and the lifter."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["SHORTHAND", "TOKEN_PATTERN", "Token", "reading_words", "span_text", "tokenize"]

#: A word (letters/digits, with inner apostrophes, hyphens, dots, ampersands) or one symbol.
TOKEN_PATTERN = r"\w+(?:['\u2019\-&.]\w+)*|[^\w\s]"
_TOKEN_RE = re.compile(TOKEN_PATTERN)


@dataclass(frozen=True)
class Token:
    """A token of a command and where it is: ``command[start:end] == text``."""

    text: str
    start: int
    end: int


def span_text(text: str, tokens: Sequence[Token], start: int, end: int) -> str:
    """Return the command's text from token ``start`` to token ``end`` (exclusive)."""
    return text[tokens[start].start: tokens[end - 1].end]


def tokenize(command: str) -> list[Token]:
    """Return the tokens of ``command`` with their character offsets."""
    return [Token(m.group(0), m.start(), m.end()) for m in _TOKEN_RE.finditer(command)]


#: Texting shorthand, spelled out for the tagger ("the bike n the bus stop", "til i say so").
SHORTHAND = {"n": "and", "til": "until", "till": "until", "b4": "before", "thru": "through",
             "u": "you", "ur": "your", "r": "are", "bc": "because", "cuz": "because"}
#: Words before which a lone "2" is "to" ("go 2 the car"), not a number.
_AFTER_TO = frozenset({"the", "a", "an", "my", "your", "that", "this"})


def reading_words(words: list[str]) -> list[str]:
    """Return the words as the tagger reads them: lower-case shorthand spelled out.

    Only lower-case words are read (a name's "N" or "U" stays), and "2" only before an
    article ("go 2 the car"); the command's text and offsets are unchanged.
    """
    read = []
    for index, word in enumerate(words):
        following = words[index + 1].lower() if index + 1 < len(words) else ""
        if word in SHORTHAND:
            read.append(SHORTHAND[word])
        elif word == "2" and following in _AFTER_TO:
            read.append("to")
        else:
            read.append(word)
    return read
