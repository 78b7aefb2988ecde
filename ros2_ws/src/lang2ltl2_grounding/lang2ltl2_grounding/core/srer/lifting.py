"""Lifting: replace each referring expression of a command by a symbol, and parse it.

Symbols are given in order of first appearance (``a b c d h``, Lang2LTL's set). Two mentions
of the same expression (same words, ignoring case and a leading article) get the same symbol,
so "visit the bank at most twice, and go to the bank only after the park" lifts to "visit a at
most twice, and go to a only after b". Outside the expressions, a standalone word that is a
symbol (the article "a": "take a left, then go to the bank") is written "an" (or left out, for
b c d h), so the lifted command's symbols are exactly the expressions.

Each expression's relation, figure and grounds come from the recognizer (the embedded role
tagger gives them with its spans) or, when it gives none, from the deterministic
:func:`~lang2ltl2_grounding.core.srer.parser.parse_expression`. An expression without a figure
("the east of the station": a place east of the station) is a predicate with an empty figure.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from lang2ltl2_grounding.core.commands import MAX_COMMAND_CHARACTERS, validate_command
from lang2ltl2_grounding.core.errors import UnsupportedCommandError
from lang2ltl2_grounding.core.srer.parser import ParsedExpression, parse_expression
from lang2ltl2_grounding.core.types import LIFTED_SYMBOLS, LiftedCommand, SpatialPredicate

__all__ = ["MAX_COMMAND_CHARACTERS", "expression_key", "lift", "validate_command"]

_ARTICLES = ("the ", "a ", "an ")
#: A symbol letter standing alone: not a letter of a contraction ("I'd", "y'all").
_SYMBOL_WORD = re.compile(r"(?<![\w'’])(" + "|".join(LIFTED_SYMBOLS) + r")(?![\w'’])",
                          re.IGNORECASE)


def _outside_text(text: str) -> str:
    """Text between expressions, with standalone symbol words replaced (see module doc)."""
    return _SYMBOL_WORD.sub(lambda m: "an" if m.group(1).lower() == "a" else "", text)


def expression_key(expression: str) -> str:
    """Return the identity of an expression for symbol sharing: lower case, no article."""
    key = " ".join(expression.lower().split())
    for article in _ARTICLES:
        if key.startswith(article) and len(key) > len(article):
            return key[len(article):]
    return key


def lift(command: str, spans: Sequence[tuple[int, int]],
         parses: Sequence[ParsedExpression | None] | None = None) -> LiftedCommand:
    """Return the lifted command for character ``spans`` (start, end) of the REs of ``command``.

    ``parses``, when given, holds each span's relation / figure / grounds (None: parse it
    here). Raises UnsupportedCommandError when there is no span, more distinct expressions
    than symbols, or an expression that gives a relation but no place to find.
    """
    given = list(parses) if parses is not None else [None] * len(spans)
    parse_of: dict[tuple[int, int], ParsedExpression | None] = {}
    for (s, e), parsed in zip(spans, given, strict=True):
        if 0 <= s < e <= len(command):
            parse_of.setdefault((int(s), int(e)), parsed)
    kept: list[tuple[int, int]] = []
    for start, end in sorted(parse_of):
        if kept and start < kept[-1][1]:
            continue  # overlapping spans: keep the first
        kept.append((start, end))
    if not any(any(c.isalnum() for c in command[s:e]) for s, e in kept):
        raise UnsupportedCommandError(
            f"found no landmark or object to go to or avoid in {command!r}; name the places "
            "of the map the robot should visit or avoid, e.g. 'go to the bakery and then the "
            "red car near the bank'"
        )
    symbols: dict[str, str] = {}
    predicates: list[SpatialPredicate] = []
    pieces: list[str] = []
    cursor = 0
    for start, end in kept:
        expression = command[start:end].strip(" ,;:")
        if not any(character.isalnum() for character in expression):
            continue
        key = expression_key(expression)
        if key not in symbols:
            if len(symbols) == len(LIFTED_SYMBOLS):
                names = ", ".join(repr(p.expression) for p in predicates)
                raise UnsupportedCommandError(
                    f"the command names more than {len(LIFTED_SYMBOLS)} places ({names}, "
                    f"{expression!r}, ...); Lang2LTL's symbol set has {len(LIFTED_SYMBOLS)}: "
                    "split it into several commands"
                )
            symbol = LIFTED_SYMBOLS[len(symbols)]
            symbols[key] = symbol
            parsed = parse_of[(start, end)] or parse_expression(expression)
            if parsed.relation and not all(parsed.grounds):
                raise UnsupportedCommandError(
                    f"{expression!r} says {parsed.relation!r} but not of what; name the "
                    f"reference landmark, e.g. 'the car {parsed.relation} the bank'"
                )
            if parsed.relation and parsed.figure.lower() in ("the", "a", "an"):
                parsed = ParsedExpression(parsed.relation, "", parsed.grounds)
            predicates.append(
                SpatialPredicate(
                    symbol=symbol,
                    expression=expression,
                    relation=parsed.relation,
                    figure=parsed.figure,
                    grounds=parsed.grounds,
                )
            )
        # Punctuation stripped off the expression's ends stays in the lifted command.
        inner_start = command.index(expression, start)
        pieces.append(_outside_text(command[cursor:inner_start]))
        pieces.append(symbols[key])
        pieces.append(_outside_text(command[inner_start + len(expression):end]))
        cursor = end
    pieces.append(_outside_text(command[cursor:]))
    lifted = "".join(pieces)
    return LiftedCommand(command=command, lifted_command=lifted, predicates=tuple(predicates))
