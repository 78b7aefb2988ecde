"""Lifting: replace each referring expression of a command by a symbol, and parse it.

Symbols are given in order of first appearance (``a b c d h``, Lang2LTL's set). Two mentions
of the same expression (same words, ignoring case and a leading article) get the same symbol,
so "visit the bank at most twice, and go to the bank only after the park" lifts to "visit a at
most twice, and go to a only after b". A later bare mention of a described place by its figure
alone, with "the", "that" or "this" ("go to the kiosk east of the bank, then come back to the
kiosk", "... whenever you are at that kiosk") is that place again and gets its symbol, when
exactly one earlier expression has that figure (:func:`mention_key`); the predicates list each
place once. Outside the expressions, a standalone word that is a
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

__all__ = ["MAX_COMMAND_CHARACTERS", "expression_key", "lift", "mention_key", "validate_command"]

_ARTICLES = ("the ", "a ", "an ")
#: Words that open a repeated mention of a place described before ("that kiosk").
_MENTION_DETERMINERS = ("the same ", "the ", "that ", "this ")
#: A symbol letter standing alone: not a letter of a contraction ("I'd", "y'all").
_SYMBOL_WORD = re.compile(r"(?<![\w'’])(" + "|".join(LIFTED_SYMBOLS) + r")(?![\w'’])",
                          re.IGNORECASE)


def _outside_text(text: str) -> str:
    """Text between expressions, with standalone symbol words replaced (see module doc)."""
    return _SYMBOL_WORD.sub(lambda m: "an" if m.group(1).lower() == "a" else "", text)


def _without_opening(phrase: str, openings: Sequence[str]) -> str:
    """Return the phrase lower-cased, single-spaced, without the first opening it starts with."""
    key = " ".join(phrase.lower().split())
    for opening in openings:
        if key.startswith(opening) and len(key) > len(opening):
            return key[len(opening):]
    return key


def expression_key(expression: str) -> str:
    """Return the identity of an expression for symbol sharing: lower case, no article."""
    return _without_opening(expression, _ARTICLES)


def mention_key(phrase: str) -> str:
    """Return the words of a figure or bare mention without its determiner, lower case.

    "the kiosk", "that kiosk", "this kiosk", "the same kiosk" and "kiosk" share "kiosk".
    """
    return _without_opening(phrase, _MENTION_DETERMINERS)


def _repeated_mention(parsed: ParsedExpression, predicates: Sequence[SpatialPredicate]
                      ) -> str | None:
    """Return the symbol a bare mention repeats: the one earlier relational figure it names."""
    if parsed.relation or parsed.grounds:
        return None
    key = mention_key(parsed.figure)
    same = [p.symbol for p in predicates
            if p.relation and p.figure and mention_key(p.figure) == key]
    return same[0] if len(same) == 1 else None


def _new_symbol(predicates: Sequence[SpatialPredicate], expression: str) -> str:
    """Return the next free symbol (one per predicate); raise when none is left."""
    if len(predicates) == len(LIFTED_SYMBOLS):
        names = ", ".join(repr(p.expression) for p in predicates)
        raise UnsupportedCommandError(
            f"the command names more than {len(LIFTED_SYMBOLS)} places ({names}, "
            f"{expression!r}, ...); Lang2LTL's symbol set has {len(LIFTED_SYMBOLS)}: "
            "split it into several commands"
        )
    return LIFTED_SYMBOLS[len(predicates)]


def _predicate(symbol: str, expression: str, parsed: ParsedExpression) -> SpatialPredicate:
    """Return an expression's predicate; raise when it gives a relation but no place."""
    if parsed.relation and not all(parsed.grounds):
        raise UnsupportedCommandError(
            f"{expression!r} says {parsed.relation!r} but not of what; name the "
            f"reference landmark, e.g. 'the car {parsed.relation} the bank'"
        )
    figure = parsed.figure
    if parsed.relation and figure.lower() in ("the", "a", "an"):
        figure = ""
    return SpatialPredicate(symbol=symbol, expression=expression, relation=parsed.relation,
                            figure=figure, grounds=parsed.grounds)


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
            reading: ParsedExpression = parse_of[(start, end)] or parse_expression(expression)
            repeated = _repeated_mention(reading, predicates)
            if repeated is not None:
                symbols[key] = repeated
            else:
                symbols[key] = _new_symbol(predicates, expression)
                predicates.append(_predicate(symbols[key], expression, reading))
        # Punctuation stripped off the expression's ends stays in the lifted command.
        inner_start = command.index(expression, start)
        pieces.append(_outside_text(command[cursor:inner_start]))
        pieces.append(symbols[key])
        pieces.append(_outside_text(command[inner_start + len(expression):end]))
        cursor = end
    pieces.append(_outside_text(command[cursor:]))
    lifted = "".join(pieces)
    return LiftedCommand(command=command, lifted_command=lifted, predicates=tuple(predicates))
