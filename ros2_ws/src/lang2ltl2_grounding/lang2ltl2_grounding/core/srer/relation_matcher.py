"""Map a relation phrase the lexicons do not list to a known relation, or refuse it.

:class:`RelationMatcher` first reads the phrase with
:func:`~lang2ltl2_grounding.core.srer.roles.canonical_relation` (``core/relations.py``'s
phrasings and the SRER lexicon's,
:data:`~lang2ltl2_grounding.core.srer.lexicon.READ_RELATION_PHRASES`); a phrase still
unknown goes to the relation of the most similar known phrasing by sentence embedding
(all-MiniLM-L6-v2, the REG model, loaded only when such a phrase first appears), plus
:data:`DIRECTION_BONUS` when the two share a direction word ("on the western flank of" ->
"west of"). An unlisted phrase with a word of
:data:`~lang2ltl2_grounding.core.srer.lexicon.NON_SPATIAL_WORDS` ("miles away from"), below
:data:`MIN_SIMILARITY` (calibrated on the SRER dev set's unlisted phrases,
``lang2ltl2_eval/srer/data/dev_relations.jsonl``), or for a phrase of
:data:`~lang2ltl2_grounding.core.srer.lexicon.UNSUPPORTED_RELATION_PHRASES`, the command is
refused with an UnsupportedCommandError naming the phrase: it is never grounded to its
reference landmark instead.
"""

from __future__ import annotations

import re
import threading
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from lang2ltl2_grounding.core.errors import UnsupportedCommandError
from lang2ltl2_grounding.core.relations import EXTRA_RELATIONS, RELATION_PHRASES, RELATIONS
from lang2ltl2_grounding.core.srer.lexicon import (
    NON_SPATIAL_WORDS,
    READ_RELATION_PHRASES,
    UNSUPPORTED_RELATION_PHRASES,
)
from lang2ltl2_grounding.core.srer.roles import canonical_relation, strip_modifiers

if TYPE_CHECKING:
    from lang2ltl2_grounding.core.embeddings import TextEmbedder

__all__ = ["DIRECTION_BONUS", "MIN_SIMILARITY", "RelationMatch", "RelationMatcher"]

#: Least similarity (cosine + bonus) for an unlisted phrase to take a known relation.
MIN_SIMILARITY = 0.62
#: Added when a known phrasing shares a direction word with the phrase.
DIRECTION_BONUS = 0.15
_DIRECTION_WORDS = frozenset({
    "left", "right", "front", "behind", "back", "rear", "north", "south", "east", "west",
    "northeast", "northwest", "southeast", "southwest", "northern", "southern", "eastern",
    "western", "near", "next", "beside", "between", "opposite", "across", "adjacent", "close",
    "ahead", "lefthand", "righthand", "northerly", "southerly", "easterly", "westerly",
})
_SUPPORTED = ", ".join((*RELATIONS, *EXTRA_RELATIONS))


class RelationMatch(NamedTuple):
    """The known relation nearest a phrase: similarity is cosine plus bonus."""

    relation: str
    similarity: float
    phrasing: str


class RelationMatcher:
    """Read relation phrases; unlisted ones by embedding similarity (module docstring).

    Args:
        embedder: a text embedder; None: the packaged all-MiniLM-L6-v2, loaded when first
            needed.
        min_similarity: the refusal threshold.

    """

    def __init__(self, embedder: TextEmbedder | None = None,
                 min_similarity: float = MIN_SIMILARITY) -> None:
        self._embedder = embedder
        self.min_similarity = float(min_similarity)
        table = {**RELATION_PHRASES, **READ_RELATION_PHRASES}
        self._phrases = sorted(table)
        self._relations = [table[p] for p in self._phrases]
        self._vectors: np.ndarray | None = None
        self._lock = threading.Lock()

    def _embedder_or_default(self) -> TextEmbedder:
        if self._embedder is None:
            from lang2ltl2_grounding.core.embeddings import SentenceTransformerEmbedder

            self._embedder = SentenceTransformerEmbedder()
        return self._embedder

    def nearest(self, phrase: str, grounds: int | None = None) -> RelationMatch:
        """Return the best known relation for ``phrase`` by embedding, whatever its score."""
        embedder = self._embedder_or_default()
        with self._lock:
            if self._vectors is None:
                self._vectors = embedder.embed(self._phrases)
            vectors = self._vectors
        text = " ".join(phrase.lower().split())
        similarities = vectors @ embedder.embed([text])[0]
        words = set(re.findall(r"[a-z]+", text)) & _DIRECTION_WORDS
        if words:
            similarities = similarities + np.array([
                DIRECTION_BONUS if words & set(p.replace("-", " ").split()) else 0.0
                for p in self._phrases])
        if grounds is not None:
            allowed = np.array([(r == "between") == (grounds == 2) for r in self._relations])
            similarities = np.where(allowed, similarities, -np.inf)
        best = int(np.argmax(similarities))
        return RelationMatch(self._relations[best], float(similarities[best]),
                             self._phrases[best])

    def match(self, phrase: str, grounds: int | None = None, expression: str = "") -> str:
        """Return the canonical relation of ``phrase`` (``grounds``: how many were found).

        Raises UnsupportedCommandError naming the phrase (and ``expression``) when it is a
        relation without geometry here or no known relation is similar enough.
        """
        known = canonical_relation(phrase, READ_RELATION_PHRASES)
        where = f" in {expression!r}" if expression else ""
        if any(p in UNSUPPORTED_RELATION_PHRASES for p in strip_modifiers(phrase)):
            raise UnsupportedCommandError(
                f"the spatial relation {phrase!r}{where} is not supported; use one of: "
                f"{_SUPPORTED}")
        if known == "between" and grounds == 1:
            raise UnsupportedCommandError(
                f"{phrase!r}{where} needs two reference landmarks; say 'between X and Y'")
        if known is not None and (grounds is None or (known == "between") == (grounds == 2)):
            return known
        # "far" is a distance, "the far side of" a side.
        words = set(re.findall(r"[a-z]+", re.sub(r"\bfar (side|end)\b", r"\1", phrase.lower())))
        if known is None and words & NON_SPATIAL_WORDS:
            raise UnsupportedCommandError(
                f"the spatial relation {phrase!r}{where} is not supported (no known relation "
                f"means it); use one of: {_SUPPORTED}")
        match = self.nearest(phrase, grounds)
        if match.similarity < self.min_similarity:
            raise UnsupportedCommandError(
                f"the spatial relation {phrase!r}{where} is not one the robot knows (closest: "
                f"{match.relation!r}, similarity {match.similarity:.2f} < "
                f"{self.min_similarity:.2f}); rephrase it with one of: {_SUPPORTED}")
        return match.relation
