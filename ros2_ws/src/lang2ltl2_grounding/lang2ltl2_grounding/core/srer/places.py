"""Which of the tagger's expressions are places, and how they read: rules on its output.

The role tagger (:mod:`.tagger`, decoded by :mod:`.roles` with the map's names from
:mod:`.gazetteer`) marks expressions word by word; these rules, each with its tests in
``test/test_srer.py`` and ``test/test_srer_gazetteer.py``, then drop what is no place and join
what is one place, before lifting:

- :func:`without_leading_verb`: a one-word "place" opening the command right before another,
  a verb, is the imperative ("loop red pelican music, ...");
- :func:`is_speaker`: a relational expression whose figure is a personal pronoun ("I mean on
  the far side of it") is the speaker talking;
- :func:`names_nothing`: words that name nothing by themselves ("at some point", "bring us
  back") or a phrase of time are no place;
- :func:`named_places`: "<description> called <name>" is the name;
- :func:`relation_outside_names`: a relation the tagger left inside a figure is read by the
  parser when its words lie outside every name the map knows ("the bank behind Kiila").
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lang2ltl2_grounding.core.srer.parser import ParsedExpression, parse_expression
from lang2ltl2_grounding.core.srer.roles import PRONOUNS, RoleExpression
from lang2ltl2_grounding.core.srer.text import Token, span_text

__all__ = ["NAMING_WORDS", "is_speaker", "named_places", "names_nothing",
           "relation_outside_names", "without_leading_verb"]

#: Grounds that point back instead of naming ("near it").
_GROUND_PRONOUNS = frozenset({"it", "them", "this", "that", "there", "here", "this one",
                              "that one"})
#: Words between a description and the name it introduces ("the sushi place called Ruk").
NAMING_WORDS = frozenset({"called", "named", "known as", "by the name of"})


def named_places(text: str, spans: list[tuple[int, int]], parses: list[ParsedExpression]
                ) -> tuple[list[tuple[int, int]], list[ParsedExpression]]:
    """Join "<description> called <name>" into one place, the name (its parse stands)."""
    joined_spans: list[tuple[int, int]] = []
    joined_parses: list[ParsedExpression] = []
    for span, parsed in zip(spans, parses, strict=True):
        if joined_spans and not parsed.relation and " ".join(
                text[joined_spans[-1][1]:span[0]].lower().split()) in NAMING_WORDS:
            joined_spans[-1] = (joined_spans[-1][0], span[1])
            joined_parses[-1] = parsed
            continue
        joined_spans.append(span)
        joined_parses.append(parsed)
    return joined_spans, joined_parses


#: Words that name nothing by themselves: an expression made only of them ("at some point",
#: "before an earlier one", "bring us back there") is no place.
_NOUNLESS_WORDS = PRONOUNS | frozenset({
    "a", "an", "the", "some", "any", "each", "every", "all", "both", "either", "neither",
    "another", "other", "later", "earlier", "back", "again",
})
#: Noun phrases of time and manner, never places ("at some point", "at all times").
_TIME_PHRASES = frozenset({
    "some point", "any point", "one point", "some time", "any time", "all times", "all time",
    "the same time", "the end", "the moment", "the way", "the whole time", "the time",
})


def names_nothing(tokens: Sequence[Token], expression: RoleExpression,
                  names: tuple[np.ndarray, np.ndarray] | None) -> bool:
    """Return whether an expression outside every name is no place (nounless, or a time)."""
    start, end = expression.span
    if names is not None and names[1][start:end].any():
        return False
    words = [tokens[p].text.lower() for p in range(start, end)]
    return all(w in _NOUNLESS_WORDS for w in words) or " ".join(words) in _TIME_PHRASES


def is_speaker(tokens: Sequence[Token], expression: RoleExpression) -> bool:
    """Return whether a relational expression's figure is a personal pronoun ("I ... of it")."""
    if expression.figure is None or not expression.relation:
        return False
    start, end = expression.figure
    return end - start == 1 and tokens[start].text.lower() in PRONOUNS


def without_leading_verb(tokens: Sequence[Token], found: list[RoleExpression],
                         names: tuple[np.ndarray, np.ndarray] | None) -> list[RoleExpression]:
    """Drop a one-word "place" that opens the command right before another: the verb.

    "loop red pelican music, the sports shop and ..." is tagged "loop" | "red pelican music"
    | ...; a command's first word, a verb by the lexicon (``acceptance.is_verb``), outside
    every map name, with the next expression starting right after it, is the imperative.
    """
    from lang2ltl2_grounding.core.acceptance import is_verb

    if len(found) < 2 or found[0].span != (0, 1) or found[1].span[0] != 1:
        return found
    word = tokens[0].text
    if (names is not None and names[1][0]) or not word.isalpha() or not is_verb(word.lower()):
        return found
    return found[1:]


def relation_outside_names(text: str, tokens: Sequence[Token], expression: RoleExpression,
                           names: tuple[np.ndarray, np.ndarray] | None
                          ) -> ParsedExpression | None:
    """Return the parser's reading of an expression the tagger gave no relation, or None.

    Only with the map's names: "the bank behind Kiila", tagged as one figure, is read by
    :func:`~lang2ltl2_grounding.core.srer.parser.parse_expression` when the words between its
    figure and its ground lie outside every name the map knows, so "Cafe by the Sea" (a name)
    stays one figure. Without names the tagger's reading stands (a name cannot be told
    apart), unless the ground is a pronoun ("the bank near it"): then the relation is read,
    and REG refuses the pronoun, so that the relation is never dropped without a word.
    """
    start, end = expression.span
    whole = span_text(text, tokens, start, end)
    parsed = parse_expression(whole)
    if not parsed.relation or not parsed.figure or not all(parsed.grounds):
        return None
    if names is None:
        pronouns = all(g.lower() in _GROUND_PRONOUNS for g in parsed.grounds)
        return parsed if pronouns else None
    offset = tokens[start].start
    figure_end = whole.find(parsed.figure) + len(parsed.figure)
    ground_start = whole.find(parsed.grounds[0], figure_end)
    if figure_end < len(parsed.figure) or ground_start < 0:
        return None
    _, roles = names
    for position in range(start, end):
        inside = offset + figure_end <= tokens[position].start < offset + ground_start
        if inside and roles[position]:
            return None  # the relation's words belong to a name
    return parsed
