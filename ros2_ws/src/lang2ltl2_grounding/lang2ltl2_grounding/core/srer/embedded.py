"""The embedded SRER backend: the committed role tagger, relation reading, then lifting."""

from __future__ import annotations

import threading
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from lang2ltl2_grounding.core.srer.gazetteer import CONTINUE, NameGazetteer
from lang2ltl2_grounding.core.srer.lexicon import READ_RELATION_PHRASES
from lang2ltl2_grounding.core.srer.lifting import lift, validate_command
from lang2ltl2_grounding.core.srer.parser import ParsedExpression
from lang2ltl2_grounding.core.srer.places import (
    NAMING_WORDS,
    is_speaker,
    named_places,
    names_nothing,
    relation_outside_names,
    without_leading_verb,
)
from lang2ltl2_grounding.core.srer.relation_matcher import RelationMatcher
from lang2ltl2_grounding.core.srer.roles import RoleExpression, canonical_relation
from lang2ltl2_grounding.core.srer.tagger import DEFAULT_MODEL_PATH, SpanTagger
from lang2ltl2_grounding.core.srer.text import Token, reading_words, span_text, tokenize
from lang2ltl2_grounding.core.types import LiftedCommand

if TYPE_CHECKING:
    from lang2ltl2_grounding.core.embeddings import TextEmbedder

__all__ = ["EmbeddedSpatialReferenceRecognizer"]

_ARTICLES = frozenset({"the", "a", "an"})


class EmbeddedSpatialReferenceRecognizer:
    """Find, parse and lift the referring expressions of a command, offline, on the CPU.

    The role tagger (about 1 M parameters, ``models/srer/tagger.pt``, checked against its
    SHA-256) marks each referring expression and the role of each of its words: figure,
    relation, ground(s), filler (:mod:`~lang2ltl2_grounding.core.srer.roles`). The relation
    words are read by :class:`~lang2ltl2_grounding.core.srer.relation_matcher.RelationMatcher`
    (lexicons first, then embedding similarity, or a refusal naming the phrase);
    :func:`~lang2ltl2_grounding.core.srer.lifting.lift` assigns the symbols.

    Args:
        model_path: the tagger file; default: the committed model.
        tagger: an already loaded tagger (overrides ``model_path``).
        threads: torch CPU threads for inference (1: the embedded backend shares the CPU).
        embedder: text embedder for unlisted relation phrases; None: the packaged
            all-MiniLM-L6-v2, loaded only when such a phrase first appears.

    """

    def __init__(
        self,
        model_path: Path | str = DEFAULT_MODEL_PATH,
        tagger: SpanTagger | None = None,
        threads: int = 1,
        embedder: TextEmbedder | None = None,
    ) -> None:
        if tagger is None:
            import torch

            if threads > 0 and torch.get_num_threads() > threads:
                torch.set_num_threads(threads)
            tagger = SpanTagger.load(Path(model_path))
        self.tagger = tagger
        self.relations = RelationMatcher(embedder)
        self._lock = threading.Lock()
        self._gazetteer: NameGazetteer | None = None

    def use_landmark_names(self, names: Sequence[str]) -> None:
        """Keep these names (the map's landmarks) whole when tagging (``core/srer/gazetteer``).

        Called again when the map changes; an empty list turns the gazetteer off.
        """
        gazetteer = NameGazetteer(names)
        self._gazetteer = gazetteer if gazetteer.size else None

    def _tag_many(self, commands: Sequence[str], batch_size: int = 128
                  ) -> list[tuple[list[Token], list[RoleExpression],
                                  tuple[np.ndarray, np.ndarray] | None]]:
        """Return each command's tokens, tagged expressions and gazetteer (links, name roles)."""
        tokenized = [tokenize(command) for command in commands]
        gazetteer = self._gazetteer
        results: list[tuple[list[Token], list[RoleExpression],
                            tuple[np.ndarray, np.ndarray] | None]] = []
        for offset in range(0, len(tokenized), batch_size):
            batch = [[t.text for t in tokens] for tokens in tokenized[offset: offset + batch_size]]
            names = [None if gazetteer is None else gazetteer.constraints(words)
                     for words in batch]
            with self._lock:
                found = self.tagger.predict_expressions(
                    [reading_words(words) for words in batch], names)
            results.extend(zip(tokenized[offset: offset + batch_size], found, names,
                               strict=True))
        return results

    def find_expressions(self, command: str) -> list[tuple[int, int]]:
        """Return the character spans (start, end) of the REs of an already validated command."""
        return self.find_expressions_many([command])[0]

    def find_expressions_many(
        self, commands: Sequence[str], batch_size: int = 128
    ) -> list[list[tuple[int, int]]]:
        """Return :meth:`find_expressions` of each command, tagging them in batches."""
        return [[(tokens[e.span[0]].start, tokens[e.span[1] - 1].end) for e in found]
                for tokens, found, _ in self._tag_many(commands, batch_size)]

    def recognize(self, command: str) -> LiftedCommand:
        """Return the lifted command and one spatial predicate per symbol.

        Raises InvalidCommandError (empty, over 2,000 characters, not text) and
        UnsupportedCommandError (no referring expression, more than five, a relation that is
        not supported or not similar enough to a known one).
        """
        return self.recognize_many([command])[0]

    def recognize_many(self, commands: Sequence[str]) -> list[LiftedCommand]:
        """Return :meth:`recognize` of each command, tagging them in batches (errors raise)."""
        texts = [validate_command(command) for command in commands]
        lifted = []
        for text, (tokens, found, names) in zip(texts, self._tag_many(texts), strict=True):
            found = [e for e in without_leading_verb(tokens, found, names)
                     if not is_speaker(tokens, e) and not names_nothing(tokens, e, names)]
            spans = [(tokens[e.span[0]].start, tokens[e.span[1] - 1].end) for e in found]
            parses = [self._parse(text, tokens, expression, names) for expression in found]
            lifted.append(lift(text, *named_places(text, spans, parses)))
        return lifted

    def _parse(self, text: str, tokens: Sequence[Token], expression: RoleExpression,
               names: tuple[np.ndarray, np.ndarray] | None = None) -> ParsedExpression:
        """Return the relation / figure / grounds of one tagged expression.

        ``names``: the gazetteer's (links, name roles) of the command's tokens, if any.
        """
        start, end = expression.span
        links = None if names is None else names[0]
        if not expression.relation:
            return relation_outside_names(text, tokens, expression, names) or ParsedExpression(
                "", span_text(text, tokens, start, end), ())
        phrase = " ".join(tokens[p].text for p in expression.relation).replace(" - ", "-")
        grounds = [(s, e) for s, e in expression.grounds]
        if phrase.lower() in NAMING_WORDS and len(grounds) == 1:  # "a pizza place named X"
            return ParsedExpression("", span_text(text, tokens, *grounds[0]), ())
        listed = canonical_relation(phrase, READ_RELATION_PHRASES)
        if listed == "between" and len(grounds) == 1:
            grounds = _split_at_and(tokens, *grounds[0], links) or grounds
        elif listed not in (None, "between") and len(grounds) > 1:
            grounds = [(grounds[0][0], grounds[-1][1])]
        elif len(grounds) > 2:
            grounds = [grounds[0], (grounds[1][0], grounds[-1][1])]
        whole = span_text(text, tokens, start, end)
        relation = self.relations.match(phrase, len(grounds), whole)
        figure = ""
        if expression.figure is not None:
            figure = _strip_article(span_text(text, tokens, *expression.figure))
        return ParsedExpression(
            relation, figure,
            tuple(_strip_article(span_text(text, tokens, s, e)) for s, e in grounds))


def _strip_article(phrase: str) -> str:
    """Return the phrase without a leading article (when more words follow)."""
    first, _, rest = phrase.partition(" ")
    return rest.strip() if first.lower() in _ARTICLES and rest.strip() else phrase


def _split_at_and(tokens: Sequence[Token], start: int, end: int,
                  links: np.ndarray | None = None) -> list[tuple[int, int]]:
    """Split one ground run of a "between" at its first inner "and" / "&" (or nothing).

    An "and" / "&" inside a landmark name ("Friends & Brgrs") is not a split (``links``).
    """
    for position in range(start + 1, end - 1):
        if links is not None and links[position] == CONTINUE:
            continue
        if tokens[position].text.lower() in ("and", "&"):
            return [(start, position), (position + 1, end)]
    return []
