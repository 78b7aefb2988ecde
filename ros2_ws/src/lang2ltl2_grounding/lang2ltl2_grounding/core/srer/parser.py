"""Deterministic parse of one referring expression into figure / relation / ground(s).

Inside an RE span, the leftmost relation phrasing of
:data:`~lang2ltl2_grounding.core.relations.RELATION_PHRASES` that has words before it is the
relation (the longest phrasing at that position wins: "to the left side of" over "left of").
The words before it are the figure, the words after it the ground; for "between" the ground
words are split at an "and" into two grounds. Leading articles ("the", "a", "an") are dropped
from figure and grounds. An RE with no relation phrasing names a landmark directly: its figure
is the whole expression.

Phrasings outside the lexicon of the shape "<to|on|at|in> the <one or two lower-case words>
[side] <of|from>" ("on the far flank of") are taken as a relation too and kept as written;
SPG maps such a phrase to the most similar known relation by embedding similarity.

This parser reads expressions that come without their parts (the remote backend's); the
embedded backend's role tagger gives figure, relation and grounds itself. It leaves out ``at``:
without the tagger's reading of capitals, "the Museum at the University" would split.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

from lang2ltl2_grounding.core.relations import RELATION_PHRASES

__all__ = ["ParsedExpression", "parse_expression"]

_ARTICLES = frozenset({"the", "a", "an"})
# Relation phrasings as token tuples, longest first.
_PHRASE_TOKENS: tuple[tuple[tuple[str, ...], str], ...] = tuple(
    sorted(
        ((tuple(phrase.replace("-", " - ").split()), relation)
         for phrase, relation in RELATION_PHRASES.items() if relation != "at"),
        key=lambda item: -len(item[0]),
    )
)
_GENERIC_PREPOSITIONS = frozenset({"to", "on", "at", "in"})
_GENERIC_END = frozenset({"of", "from"})
_LOWER_WORD = re.compile(r"^[a-z]+$")


@dataclass(frozen=True)
class ParsedExpression:
    """The parts of one RE: canonical relation ("" for none), figure and ground phrases."""

    relation: str
    figure: str
    grounds: tuple[str, ...]


def _strip_articles(words: Sequence[str]) -> str:
    """Return the words joined, without a leading article."""
    words = list(words)
    if len(words) > 1 and words[0].lower() in _ARTICLES:
        words = words[1:]
    return " ".join(words)


def _split_hyphens(words: Sequence[str]) -> list[str]:
    """Return words with inner hyphens as their own tokens ("right-hand" -> right - hand)."""
    split: list[str] = []
    for word in words:
        parts = word.split("-")
        for index, part in enumerate(parts):
            if index:
                split.append("-")
            if part:
                split.append(part)
    return split


def parse_expression(expression: str, words: Sequence[str] | None = None) -> ParsedExpression:
    """Return the relation, figure and grounds of one referring expression.

    ``words`` are the expression's tokens if already known (the recognizer passes them).
    """
    from lang2ltl2_grounding.core.srer.text import tokenize

    tokens = list(words) if words is not None else [t.text for t in tokenize(expression)]
    original = _split_hyphens(tokens)
    lowered = [word.lower() for word in original]
    for start in range(1, len(lowered)):
        for phrase, relation in _PHRASE_TOKENS:
            end = start + len(phrase)
            if end >= len(lowered) + 1 or tuple(lowered[start:end]) != phrase:
                continue
            if end == len(lowered):
                continue  # nothing after the relation: not a relation here
            figure = _join(original[:start])
            rest = original[end:]
            if relation == "between":
                grounds = _split_between(rest)
                if grounds is None:
                    continue
                return ParsedExpression(relation, _strip_articles(figure.split()), grounds)
            return ParsedExpression(
                relation, _strip_articles(figure.split()), (_strip_articles(_join(rest).split()),)
            )
    generic = _generic_relation(original)
    if generic is not None:
        return generic
    return ParsedExpression("", " ".join(expression.split()), ())


def _generic_relation(words: Sequence[str]) -> ParsedExpression | None:
    """Return the parse for an unlisted "on the far flank of"-shaped relation, if any."""
    for start in range(1, len(words) - 3):
        if words[start] not in _GENERIC_PREPOSITIONS or words[start + 1] != "the":
            continue
        for middle in (1, 2, 3):
            end = start + 2 + middle  # index of "of" / "from"
            if end >= len(words) - 1 or words[end] not in _GENERIC_END:
                continue
            inner = words[start + 2:end]
            if all(_LOWER_WORD.match(word) for word in inner):
                relation = " ".join(words[start:end + 1])
                figure = _strip_articles(_join(words[:start]).split())
                ground = _strip_articles(_join(words[end + 1:]).split())
                return ParsedExpression(relation, figure, (ground,))
    return None


def _join(words: Sequence[str]) -> str:
    """Join tokens back into a phrase, re-attaching hyphens ("right - hand" -> right-hand)."""
    return " ".join(words).replace(" - ", "-")


def _split_between(words: Sequence[str]) -> tuple[str, str] | None:
    """Split "X and Y" at the first "and" (or "&") with words on both sides."""
    for index, word in enumerate(words):
        if word.lower() in ("and", "&") and 0 < index < len(words) - 1:
            first = _strip_articles(_join(words[:index]).split())
            second = _strip_articles(_join(words[index + 1:]).split())
            return first, second
    return None
