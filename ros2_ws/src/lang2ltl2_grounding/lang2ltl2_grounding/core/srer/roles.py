"""Role tags of the SRER tagger, their decoding into expressions, and relation phrase reading.

Each token of a command gets one tag: ``O`` (outside every referring expression) or a role
inside one. A role tag starting with ``B-`` opens a new expression, ``I-`` continues it:

- ``F`` figure: the thing to find ("the red car", "Cafe by the Sea");
- ``R`` relation words ("to the left of", "north of", "up the road from", and the "the east of"
  of a figure-less expression);
- ``G`` ground: a reference landmark; two runs of ``G`` for "between";
- ``X`` filler: words of the expression with no role: a relative clause or participle ("that is",
  "standing"), a modifier of the relation ("slightly", "just"), the "and" between two grounds.

An expression opens with its figure (``B-F``) or, without a figure, with its relation (``B-R``:
"the east of the station"). The allowed transitions (:data:`ALLOWED`) keep every decoded
sequence well formed: a relation is always followed by a ground before the expression ends.

Relation phrases are read by :func:`canonical_relation`: the project's phrasings
(``core/relations.py``), then the same without modifiers ("slightly west of" -> "west of") and
without the article of a figure-less expression ("the east of" -> "east of").
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lang2ltl2_grounding.core.relations import RELATION_PHRASES

__all__ = [
    "ALLOWED",
    "MODIFIER_WORDS",
    "ROLE_TAGS",
    "RoleExpression",
    "canonical_relation",
    "decode_tags",
    "expressions_from_tags",
    "strip_modifiers",
]

#: The tagger's tags; index order is the network's output order.
ROLE_TAGS: tuple[str, ...] = ("O", "B-F", "I-F", "B-R", "I-R", "I-G", "I-X")
_INDEX = {tag: index for index, tag in enumerate(ROLE_TAGS)}
_STARTS = ("O", "B-F", "B-R")
_NEXT: dict[str, tuple[str, ...]] = {
    "O": _STARTS,
    "B-F": ("I-F", "I-R", "I-X", *_STARTS),
    "I-F": ("I-F", "I-R", "I-X", *_STARTS),
    "B-R": ("I-R", "I-G", "I-X"),
    "I-R": ("I-R", "I-G", "I-X"),
    "I-G": ("I-G", "I-X", *_STARTS),
    "I-X": ("I-X", "I-R", "I-G"),
}
#: ALLOWED[previous, next]: whether tag ``next`` may follow tag ``previous``.
ALLOWED = np.zeros((len(ROLE_TAGS), len(ROLE_TAGS)), dtype=bool)
for _previous, _following in _NEXT.items():
    for _tag in _following:
        ALLOWED[_INDEX[_previous], _INDEX[_tag]] = True
_FIRST = np.array([tag in _STARTS for tag in ROLE_TAGS])
_ROLE = [tag[2:] or "O" for tag in ROLE_TAGS]
#: Tags a landmark name's token never gets (gazetteer.IN_NAME): relation and filler words.
_NOT_IN_NAME = np.array([tag[2:] in ("R", "X") for tag in ROLE_TAGS])
#: Every tag but O.
_INSIDE = np.array([tag != "O" for tag in ROLE_TAGS])
#: The relation tags.
_RELATION = np.array([tag[2:] == "R" for tag in ROLE_TAGS])
#: Temporal connectives of the lifted command's grammar: never words of a spatial relation.
#: "do not visit the Kiosk before the Bakery" orders two visits; read as a relation ("before"
#: as "in front of") it became one place in front of another. "in front of" says the spatial
#: sense.
TEMPORAL_WORDS = frozenset({"before", "after", "until", "then"})
#: Words that are never part of a place outside a map name: negations and auxiliaries ("dont
#: go into Starbucks", "don't ever go to ..."), sign-offs ("the butcher shop pls") and days
#: ("Tonight I need you to ...").
NEVER_PLACE_WORDS = frozenset({
    "don't", "dont", "doesn't", "doesnt", "won't", "wont", "can't", "cant", "cannot",
    "shouldn't", "shouldnt", "mustn't", "mustnt", "isn't", "never", "please", "pls", "plz",
    "thanks", "thx", "thanx", "asap", "tonight", "today", "tomorrow", "yesterday",
})
#: Personal pronouns: an expression whose figure is one is the speaker talking ("I mean on the
#: far side of it"), not a place (``embedded``). A pronoun ground stays, and is refused by REG
#: ("the bank near it": no landmark matches "it"), never dropped without a word.
PRONOUNS = frozenset({"i", "me", "you", "we", "us", "they", "them", "he", "she", "him",
                      "myself", "yourself", "ourselves"})
#: Nouns that make "stop" a noun after them ("the bus stop by the bank", not "stop by").
STOP_COMPOUNDS = frozenset({"bus", "tram", "trolley", "trolleybus", "metro", "shuttle"})
#: Words before a full stop that make it an abbreviation, not a sentence end ("St. Paul").
ABBREVIATIONS = frozenset({
    "st", "dr", "mt", "mr", "mrs", "ms", "jr", "sr", "ave", "rd", "blvd", "co", "inc", "ltd",
    "no", "vs", "ft", "sq", "pl", "hwy", "etc", "dept", "univ", "bros", "corp", "intl",
})
#: Words a noun phrase never ends with: a figure or a ground never stops on one ("the frame
#: shop down by Pentik and ...", "north of O'Malleys the ...").
DANGLING_WORDS = frozenset({"the", "a", "an", "and", "or", "of"})
_FIGURE_OR_GROUND = np.array([_ROLE[index] in ("F", "G") for index in range(len(ROLE_TAGS))])
#: After a token that may not end its figure or ground run: that run goes on.
ALLOWED_AFTER_DANGLING = ALLOWED & np.array(
    [[not _FIGURE_OR_GROUND[a] or ROLE_TAGS[b] == f"I-{_ROLE[a]}"
      for b in range(len(ROLE_TAGS))] for a in range(len(ROLE_TAGS))])
#: Inside a landmark name (gazetteer.CONTINUE): the next token keeps the previous one's role run.
ALLOWED_CONTINUE = ALLOWED & np.array(
    [[_ROLE[a] == _ROLE[b] and not ROLE_TAGS[b].startswith("B-") for b in range(len(ROLE_TAGS))]
     for a in range(len(ROLE_TAGS))])
#: A name right after a name (gazetteer.BREAK): a figure or ground run ends before it.
ALLOWED_BREAK = ALLOWED & ~np.array(
    [[_ROLE[a] == _ROLE[b] in ("F", "G") and ROLE_TAGS[b].startswith("I-")
      for b in range(len(ROLE_TAGS))] for a in range(len(ROLE_TAGS))])
#: "to the <side> of" right after a figure or ground is that place's relation ("Lobby to the
#: northwest of Little Unity"), not a figure-less place of its own after a "to" of the task.
SIDE_WORDS = frozenset({
    "north", "south", "east", "west", "northeast", "northwest", "southeast", "southwest",
    "left", "right", "front", "back", "rear", "far", "other", "opposite",
})
_AFTER_PLACE_TO = np.array(
    [[not _FIGURE_OR_GROUND[a] or ROLE_TAGS[b] in ("I-R", "I-X")
      for b in range(len(ROLE_TAGS))] for a in range(len(ROLE_TAGS))])
#: A conjunction between two names (gazetteer.SEPARATE): outside every expression.
ALLOWED_SEPARATE = ALLOWED & np.array(
    [[ROLE_TAGS[b] == "O" for b in range(len(ROLE_TAGS))] for _ in range(len(ROLE_TAGS))])
#: A relation word right after a name (gazetteer.AFTER_NAME): not on the name's run, and not
#: the first word of a figure.
ALLOWED_AFTER_NAME = ALLOWED_BREAK & np.array(
    [[ROLE_TAGS[b] != "B-F" for b in range(len(ROLE_TAGS))] for _ in range(len(ROLE_TAGS))])
#: A relation word between a name and the next (gazetteer.RELATING): after a figure, only its
#: relation or a filler; otherwise as after a name.
ALLOWED_RELATING = ALLOWED_AFTER_NAME & np.array(
    [[_ROLE[a] != "F" or ROLE_TAGS[b] in ("I-R", "I-X") for b in range(len(ROLE_TAGS))]
     for a in range(len(ROLE_TAGS))])
#: Tags that may end a sentence (not inside a relation or a filler still waiting for a ground).
_LAST = np.array([tag in ("O", "B-F", "I-F", "I-G") for tag in ROLE_TAGS])

#: Words that modify a relation without changing it ("slightly west of", "just behind").
MODIFIER_WORDS = frozenset({
    "slightly", "just", "directly", "immediately", "right", "somewhat", "roughly", "about",
    "approximately", "almost", "exactly", "straight", "precisely", "a", "bit", "little", "tad",
    "few", "steps", "meters", "metres", "yards", "feet", "very", "really", "quite", "pretty",
    "much", "mostly", "due", "basically", "more", "or", "less", "fairly", "well", "far",
    "further", "farther", "some", "way", "distance", "off", "over", "out", "up", "down",
    "around", "kind", "sort", "of", "the", "to", "on", "in", "at", "is", "located",
})
_ARTICLES = ("the ", "a ", "an ")


def decode_tags(log_probabilities: np.ndarray, links: np.ndarray | None = None,
                name_roles: np.ndarray | None = None,
                tokens: Sequence[str] | None = None) -> list[int]:
    """Return the best tag sequence (tag indices) allowed by :data:`ALLOWED` (Viterbi).

    From :mod:`~lang2ltl2_grounding.core.srer.gazetteer`, one per token: ``links`` (FREE /
    CONTINUE / BREAK / SEPARATE / AFTER_NAME / RELATING) narrows the transitions into a token
    inside a landmark name, right after one or between two; ``name_roles`` (FREE / IN_NAME /
    NAMED) bars the relation and filler tags from a name's tokens, and for NAMED ones ``O``
    too. ``tokens`` (the words): a temporal connective (:data:`TEMPORAL_WORDS`) never gets a
    relation tag, a figure or ground run never ends on a :data:`DANGLING_WORDS` word outside a
    name, "to the <side> of" (:data:`SIDE_WORDS`) right after a figure or ground is its
    relation, and a sentence end outside a name (a question or exclamation mark, a semicolon,
    a full stop ending the command or before a capitalized word, not after an abbreviation)
    and a :data:`NEVER_PLACE_WORDS` word outside a name are outside every expression. A
    sequence of figures and ``O`` always remains, so a best sequence always exists.
    """
    length = log_probabilities.shape[0]
    if length == 0:
        return []
    words = [token.lower() for token in tokens] if tokens is not None else []
    outside_names = (np.ones(len(words), dtype=bool) if name_roles is None
                     else name_roles[:len(words)] == 0)
    dangling = [bool(word in DANGLING_WORDS and outside_names[index])
                for index, word in enumerate(words)] + [False] * (length - len(words))
    temporal = np.array([index for index, word in enumerate(words) if word in TEMPORAL_WORDS],
                        dtype=np.int64)
    # A question or exclamation mark, a semicolon, or a full stop ending the command or
    # followed by a capitalized word (not after an abbreviation), outside a name: no
    # expression goes on over the end of a sentence ("... Royal Palace Hotel? Bagels", "east
    # of Iso Fusion. Don't ..."). Negations, auxiliaries and sign-offs are never in a place.
    outside_always = np.array([index for index, word in enumerate(words)
                               if outside_names[index] and (
                                   word in ("?", "!", ";") or word in NEVER_PLACE_WORDS
                                   or _ends_sentence(tokens or [], index))], dtype=np.int64)
    side_to = [word == "to" and index + 2 < len(words) and words[index + 1] == "the"
               and words[index + 2] in SIDE_WORDS for index, word in enumerate(words)]
    side_to += [False] * (length - len(side_to))
    named = name_roles is not None and bool(name_roles.any())
    if temporal.size or named or outside_always.size:
        log_probabilities = log_probabilities.copy()  # the caller's scores stay as they are
    if temporal.size:
        log_probabilities[np.ix_(temporal, _RELATION)] = -np.inf
    if outside_always.size:
        log_probabilities[np.ix_(outside_always, _INSIDE)] = -np.inf
    if named:
        assert name_roles is not None
        inside = name_roles >= 1
        log_probabilities[np.ix_(inside, _NOT_IN_NAME)] = -np.inf
        log_probabilities[name_roles == 2, _INDEX["O"]] = -np.inf
    transitions = (ALLOWED, ALLOWED_CONTINUE, ALLOWED_BREAK, ALLOWED_SEPARATE,
                   ALLOWED_AFTER_NAME, ALLOWED_RELATING)
    best = np.where(_FIRST, log_probabilities[0], -np.inf)
    back = np.zeros((length, len(ROLE_TAGS)), dtype=np.int64)
    for position in range(1, length):
        allowed = ALLOWED if links is None else transitions[int(links[position])]
        if (position < len(words) and words[position] == "stop"
                and words[position - 1] in STOP_COMPOUNDS):
            allowed = allowed & ALLOWED_CONTINUE  # "bus stop": one noun, one role run
        if dangling[position - 1]:
            allowed = allowed & ALLOWED_AFTER_DANGLING
        if side_to[position]:
            allowed = allowed & _AFTER_PLACE_TO
        candidates = np.where(allowed, best[:, None], -np.inf)
        back[position] = np.argmax(candidates, axis=0)
        best = candidates.max(axis=0) + log_probabilities[position]
    best = np.where(_LAST & ~(_FIGURE_OR_GROUND & dangling[-1]), best, -np.inf)
    tags = [int(np.argmax(best))]
    for position in range(length - 1, 0, -1):
        tags.append(int(back[position, tags[-1]]))
    tags.reverse()
    return tags


def _ends_sentence(tokens: Sequence[str], index: int) -> bool:
    """Return whether token ``index`` is a full stop that ends a sentence (see decode_tags)."""
    if tokens[index] != ".":
        return False
    if index == len(tokens) - 1:
        return True
    before = tokens[index - 1].lower() if index else ""
    after = tokens[index + 1]
    return (len(before) > 1 and before not in ABBREVIATIONS and after[:1].isupper())


@dataclass(frozen=True)
class RoleExpression:
    """One referring expression found by the tagger, as token ranges (end exclusive).

    ``figure`` is None for a figure-less expression; ``relation`` None for one that names its
    landmark directly; ``grounds`` holds each run of ground tokens.
    """

    span: tuple[int, int]
    figure: tuple[int, int] | None
    relation: tuple[int, ...]
    grounds: tuple[tuple[int, int], ...]


def expressions_from_tags(tags: Sequence[str]) -> list[RoleExpression]:
    """Return the expressions of a tag sequence (tag names), in order."""
    expressions: list[RoleExpression] = []
    start = -1
    for position, tag in enumerate([*tags, "O"]):
        if (tag == "O" or tag.startswith("B-")) and start >= 0:
            expressions.append(_expression(tags, start, position))
            start = -1
        if tag.startswith("B-"):
            start = position
    return expressions


def _runs(tags: Sequence[str], start: int, end: int, role: str) -> list[tuple[int, int]]:
    """Return the maximal runs of ``role`` tags inside [start, end)."""
    runs: list[tuple[int, int]] = []
    run_start = -1
    for position in range(start, end + 1):
        inside = position < end and tags[position][2:] == role
        if inside and run_start < 0:
            run_start = position
        elif not inside and run_start >= 0:
            runs.append((run_start, position))
            run_start = -1
    return runs


def _expression(tags: Sequence[str], start: int, end: int) -> RoleExpression:
    figures = _runs(tags, start, end, "F")
    relation = tuple(p for p in range(start, end) if tags[p][2:] == "R")
    grounds = tuple(_runs(tags, start, end, "G"))
    figure = (figures[0][0], figures[-1][1]) if figures else None
    if not relation or not grounds:
        return RoleExpression((start, end), (start, end), (), ())
    return RoleExpression((start, end), figure, relation, grounds)


def _normalize(phrase: str) -> str:
    return re.sub(r"\s+", " ", phrase.replace(" - ", "-").strip().lower())


def strip_modifiers(phrase: str) -> list[str]:
    """Return ``phrase`` and the shorter phrases left by dropping leading modifier words."""
    words = _normalize(phrase).split()
    found = [" ".join(words)]
    while len(words) > 1 and words[0] in MODIFIER_WORDS:
        words = words[1:]
        found.append(" ".join(words))
    return found


def canonical_relation(phrase: str, extra: dict[str, str] | None = None) -> str | None:
    """Return the canonical relation of a relation phrase, or None when it is not known.

    Tries the phrase, then the phrase without leading modifiers ("slightly west of",
    "a bit to the left of"), then a figure-less expression's words without the article
    ("the east of" -> "east of", "the front of" -> "in front of"). ``extra`` maps more
    phrasings to canonical names.
    """
    table = {**RELATION_PHRASES, **(extra or {})}
    text = _normalize(phrase)
    candidates = strip_modifiers(text)
    for article in _ARTICLES:
        if text.startswith(article):
            candidates += strip_modifiers(text[len(article):])
    for candidate in candidates:
        for variant in (candidate, candidate.replace("-", " "), candidate.replace("-", "")):
            relation = table.get(variant)
            if relation is not None:
                return relation
            relation = table.get(_FIGURELESS.get(variant, ""))
            if relation is not None:
                return relation
    return None


# A figure-less expression's relation words without the article -> a known phrasing.
_FIGURELESS: dict[str, str] = {
    "front of": "in front of",
    "front side of": "in front of",
    "back of": "behind",
    "back side of": "behind",
    "rear of": "behind",
    "rear side of": "behind",
    "far side of": "opposite to",
    "other side of": "opposite to",
    "opposite side of": "opposite to",
    "vicinity of": "near",
    "area near": "near",
    "space between": "between",
    "middle between": "between",
}
for _direction in ("north", "south", "east", "west", "northeast", "northwest", "southeast",
                   "southwest"):
    _FIGURELESS[f"{_direction} end of"] = f"{_direction} of"
    _FIGURELESS[f"{_direction}ern side of"] = f"{_direction} of"
    _FIGURELESS[f"{_direction}ern end of"] = f"{_direction} of"
    _FIGURELESS[f"{_direction}ern part of"] = f"{_direction} of"
    _FIGURELESS[f"{_direction} part of"] = f"{_direction} of"
