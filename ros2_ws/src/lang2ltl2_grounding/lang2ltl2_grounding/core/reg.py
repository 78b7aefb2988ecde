"""REG, referring expression grounding: rank a map's landmarks for a phrase.

Each landmark is embedded once, in up to four views: its map text (:meth:`Landmark.text`:
name, OSM tags, captions); a short natural description built from its tags and captions ("a
supermarket called Jiaho supermarket"); the same description without captions (a storefront's
OCR and colour captions dilute what it is); and its kind alone ("a supermarket",
:func:`landmark_kind`), which counts only from :data:`KIND_VIEW_GATE` up (a name dilutes a
kind: "the cafe" and the tea room "Yaya Tea Garden", ``amenity=cafe``, against "Purple Dot
Cafe", a restaurant). A phrase is embedded and compared with every view by cosine similarity;
a landmark's score is the largest. Landmarks come back best first, the top ``k``.

Minimum similarity: when even the best landmark scores below ``min_similarity``
(:data:`DEFAULT_MIN_SIMILARITY`, 0.35 for all-MiniLM-L6-v2), the phrase names nothing on the map
and :class:`NoLandmarkMatchError` is raised. Calibration on the Boston landmarks (see
``test/test_reg.py``): names and kinds of landmarks score 0.37-0.91 top-1 ("Panera Bread"
0.81, "the supermarket" 0.69, "the hot pot restaurant" 0.68, "the library" 0.37), phrases
naming nothing there score at most 0.28 ("the moon" 0.28, "the ocean" 0.28, "a volcano" 0.24,
"a red car" 0.21). Embedding both texts beat either alone ("the supermarket": map text 0.45,
description 0.69; "the hot pot restaurant" is top-1 only with the description). A remote
embedder needs its own threshold.

Embedding cache: given an :class:`~lang2ltl2_grounding.core.embeddings.EmbeddingCache`, the
ranker reads the landmark vectors from disk when the embedder's identity, the text mode and
every landmark text match an entry, and writes the entry after embedding otherwise (the reg
node and ``build_pipeline``, i.e. ``lang2ltl2 ground``, pass one); a second process over the
same map embeds no landmark.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from lang2ltl2_grounding.core.errors import NoLandmarkMatchError
from lang2ltl2_grounding.core.types import Candidate

if TYPE_CHECKING:
    from semantic_map.core.model import Landmark

    from lang2ltl2_grounding.core.embeddings import EmbeddingCache, TextEmbedder

__all__ = [
    "DEFAULT_MIN_SIMILARITY",
    "DEFAULT_TOP_K",
    "KIND_VIEW_GATE",
    "LANDMARK_TEXT_MODES",
    "LandmarkRanker",
    "landmark_description",
    "landmark_kind",
]

#: Below this cosine similarity (all-MiniLM-L6-v2) the best landmark does not match at all.
DEFAULT_MIN_SIMILARITY = 0.35
#: The kind view (a landmark's kind alone, "a chinese restaurant") counts only from this
#: similarity up: short texts score high against any short phrase ("the moon" 0.35 against "a
#: school", "the library" 0.41 against "a hostel"), while a phrase naming the kind or a near
#: one scores above it ("the cafe" 0.93 against "a cafe", "the fast food place" 0.62 against
#: "a restaurant"; all-MiniLM-L6-v2).
KIND_VIEW_GATE = 0.6
#: Candidates kept per phrase (the paper's top 10).
DEFAULT_TOP_K = 10
#: Which landmark texts are embedded: the map text, the natural description, or both (max).
LANDMARK_TEXT_MODES: tuple[str, ...] = ("both", "text", "description")

# OSM keys whose value says what kind of place a landmark is, most telling first (the
# primary feature keys of the OpenStreetMap wiki's "Map features"; building last, as most
# buildings are "yes").
_KIND_KEYS = ("shop", "amenity", "tourism", "leisure", "healthcare", "historic", "office",
              "craft", "highway", "railway", "public_transport", "man_made", "aeroway",
              "waterway", "emergency", "building")
_GENERIC_VALUES = frozenset({"yes", "no", "true", "1"})
#: Keys whose values name what is sold or done, not the place: "shop=convenience" is a
#: convenience shop, "office=company" a company office; the noun is added unless the value
#: already ends with a word for such a place ("supermarket", "bakery", "department store").
_KIND_NOUNS = {"shop": "shop", "office": "office", "craft": "workshop"}
#: Amenity values that name a service, with the place they mean.
_AMENITY_PLACES = {"fast food": "fast food restaurant", "parking": "parking lot"}
#: ``highway`` values of roads (OSM's road classes): such a landmark is a street.
_ROAD_CLASSES = frozenset({
    "motorway", "trunk", "primary", "secondary", "tertiary", "unclassified", "residential",
    "service", "living street", "pedestrian", "road", "busway",
})
_PLACE_WORDS = frozenset({
    "shop", "store", "market", "supermarket", "mall", "bakery", "kiosk", "centre", "center",
    "boutique", "outlet", "pharmacy", "office", "agency", "agent", "studio", "salon",
    "parlour", "parlor", "gallery", "dealer", "laundry", "bar", "workshop",
})
# Not among them: the shop values that name the trade's person (butcher, florist, optician,
# greengrocer, newsagent, chemist, hairdresser). Their kind is "<trade> shop", which "the
# butcher shop" matches at 0.96 and "the butcher" still at 0.76; as "a butcher", a kitchen
# shop tied with it for "the butcher shop" (0.71).


def _words(value: str) -> str:
    """Return an OSM value as words: "fast_food" -> "fast food", "pizza;subs" -> "pizza, subs"."""
    return re.sub(r"\s*;\s*", ", ", value.replace("_", " ")).strip()


def _article(words: str) -> str:
    return "an" if words[:1].lower() in "aeiou" and words[:1] else "a"


def landmark_kind(landmark: Landmark) -> str:
    """Return what kind of place a landmark is, from its OSM tags; "" when they do not say.

    ``shop=convenience`` -> "convenience shop"; ``amenity=restaurant, cuisine=chinese`` ->
    "chinese restaurant"; ``highway=bus_stop`` -> "bus stop"; ``highway=residential`` ->
    "street"; ``building=college`` -> "college building".
    """
    tags = landmark.tags
    kind = ""
    for key in _KIND_KEYS:
        value = tags.get(key, "").strip()
        if not value or value.lower() in _GENERIC_VALUES:
            continue
        kind = _words(value)
        if key == "amenity":
            kind = _AMENITY_PLACES.get(kind.lower(), kind)
        elif key == "highway" and kind.lower() in _ROAD_CLASSES:
            kind = "street"
        noun = _KIND_NOUNS.get(key)
        if noun and kind.split(" ")[-1].lower() not in _PLACE_WORDS:
            kind = f"{kind} {noun}"
        if key == "building" and kind not in ("building",):
            kind = f"{kind} building"
        break
    if not kind and "building" in tags:
        kind = "building"
    cuisine = _words(tags.get("cuisine", ""))
    if cuisine and kind:
        kind = f"{cuisine} {kind}"
    return kind


def landmark_description(landmark: Landmark, captions: bool = True) -> str:
    """Return a short natural description of a landmark from its name, tags and captions.

    "Jiaho supermarket" with ``shop=supermarket`` -> "a supermarket called Jiaho supermarket";
    "Alepa" with ``shop=convenience`` -> "a convenience shop called Alepa";
    "Happy Lamb Hot Pot" with ``amenity=restaurant, cuisine=chinese`` -> "a chinese restaurant
    called Happy Lamb Hot Pot". Captions follow (unless ``captions`` is False and there is a
    name or a kind), so image-only landmarks are described too.
    """
    kind = landmark_kind(landmark)
    name = landmark.name.strip()
    if kind and name:
        text = f"{_article(kind)} {kind} called {name}"
    elif name:
        text = name
    else:
        text = f"{_article(kind)} {kind}" if kind else ""
    if text and not captions:
        return text
    captions_text = [caption.text for caption in landmark.captions if caption.text.strip()]
    # With nothing else, the id; but not for an image-only landmark, whose id is the map
    # builder's label of what it drew (the image speaks only through its captions).
    fallback = "an unnamed landmark" if landmark.images else landmark.id.replace("_", " ")
    return ". ".join(part for part in [text, *captions_text] if part) or fallback


def _kind_view(landmark: Landmark) -> str:
    """Return the text of the ranker's kind view: the kind alone ("a chinese restaurant")."""
    kind = landmark_kind(landmark)
    return f"{_article(kind)} {kind}" if kind else landmark_description(landmark, captions=False)


def _name_key(text: str) -> str:
    """Return a name or phrase folded for exact comparison (case, article, spacing)."""
    words = str(text).casefold().split()
    if len(words) > 1 and words[0] in ("the", "a", "an"):
        words = words[1:]
    return " ".join(words).strip(" .!?")


class LandmarkRanker:
    """Rank the landmarks of one map for referring expressions by embedding similarity.

    Args:
        landmarks: the map's landmarks (``SemanticMap.landmarks`` or any iterable of them).
        embedder: turns texts into unit vectors (:class:`SentenceTransformerEmbedder` by
            default in the nodes).
        min_similarity: best-candidate similarity below which a phrase matches nothing.
        map_name: used in error messages.
        text_mode: "both" (default), "text" (:meth:`Landmark.text` only) or "description".
        cache: an on-disk embedding cache for the landmark vectors; None (default): embed
            every landmark. An embedder without ``identity()`` is never cached.

    A phrase that is a landmark's name exactly (letter case, a leading article and spacing
    aside: "the rautatientori, laituri 6") scores 1.0 for that landmark: embeddings of
    proper names the model never saw put "Kirjatalo" nearer "Kirjokanta" than itself, and
    "alko fabianinkatu" nearer the street Fabianinkatu than the shop.

    Attributes:
        cache_hit: True when the landmark vectors came from the cache, False when they were
            embedded (and written to it), None without a cache.

    """

    def __init__(
        self,
        landmarks: Mapping[str, Landmark] | Iterable[Landmark],
        embedder: TextEmbedder,
        min_similarity: float = DEFAULT_MIN_SIMILARITY,
        map_name: str = "",
        text_mode: str = "both",
        *,
        cache: EmbeddingCache | None = None,
    ) -> None:
        if text_mode not in LANDMARK_TEXT_MODES:
            raise ValueError(
                f"unknown landmark text mode {text_mode!r}; use one of {LANDMARK_TEXT_MODES}"
            )
        items = landmarks.values() if isinstance(landmarks, Mapping) else landmarks
        self.landmarks: tuple[Landmark, ...] = tuple(items)
        self.embedder = embedder
        self.min_similarity = float(min_similarity)
        self.map_name = map_name
        self.text_mode = text_mode
        self._ids = [landmark.id for landmark in self.landmarks]
        self._index_of = {landmark_id: index for index, landmark_id in enumerate(self._ids)}
        self.cache_hit: bool | None = None
        texts: list[list[str]] = []
        #: Which view is the gated kind view (see KIND_VIEW_GATE), if any.
        self._kind_view_index: int | None = None
        if self.landmarks:
            if text_mode in ("both", "text"):
                texts.append([landmark.text() for landmark in self.landmarks])
            if text_mode in ("both", "description"):
                texts.append([landmark_description(landmark) for landmark in self.landmarks])
            if text_mode == "both":  # what and who it is alone: captions dilute that
                texts.append([landmark_description(landmark, captions=False)
                              for landmark in self.landmarks])
                # what it is alone: a name dilutes a kind ("the cafe" and the tea room
                # "Yaya Tea Garden", amenity=cafe, against "Purple Dot Cafe", a restaurant)
                self._kind_view_index = len(texts)
                texts.append([_kind_view(landmark) for landmark in self.landmarks])
        self._views = self._embed_views(texts, cache)
        self._named: dict[str, list[int]] = {}
        for index, landmark in enumerate(self.landmarks):  # every text view holds the name
            key = _name_key(landmark.name)
            if key:
                self._named.setdefault(key, []).append(index)

    def _embed_views(
        self, texts: list[list[str]], cache: EmbeddingCache | None
    ) -> list[np.ndarray]:
        """Return one matrix of unit vectors per text view, from the cache when it has them."""
        if not texts:
            return []
        from lang2ltl2_grounding.core.embeddings import embedder_identity

        identity = embedder_identity(self.embedder) if cache is not None else None
        key = ""
        if cache is not None and identity is not None:
            key = cache.key(identity, self.text_mode, texts)
            cached = cache.load(key, len(texts), len(self.landmarks))
            if cached is not None:
                self.cache_hit = True
                return cached
        # Each distinct text once: most landmarks have no captions, so the caption-free
        # description repeats the description.
        unique = list(dict.fromkeys(text for view in texts for text in view))
        vectors = np.asarray(self.embedder.embed(unique), dtype=np.float32)
        row_of = {text: row for row, text in enumerate(unique)}
        views = [vectors[[row_of[text] for text in view]] for view in texts]
        if cache is not None and identity is not None:
            self.cache_hit = False
            cache.store(key, views, {"identity": identity, "text_mode": self.text_mode,
                                     "map_name": self.map_name, "landmarks": len(self.landmarks)})
        return views

    def prepare(self) -> None:
        """Load the embedder's model now (one phrase embedded), not at a command's phrase.

        A node calls this when its map arrives, so no command pays for the model's loading.
        """
        self.embedder.embed(["a landmark"])

    def similarities(self, expression: str) -> np.ndarray:
        """Return the cosine similarity of ``expression`` to every landmark, in map order."""
        if not self.landmarks:
            return np.zeros(0, dtype=np.float32)
        query = self.embedder.embed([expression])[0]
        scores = [view @ query for view in self._views]
        if self._kind_view_index is not None:
            kind = scores[self._kind_view_index]
            scores[self._kind_view_index] = np.where(kind >= KIND_VIEW_GATE, kind, 0.0)
        best: np.ndarray = np.max(np.stack(scores), axis=0)
        named = self._named.get(_name_key(expression))
        if named:
            best[named] = 1.0
        return best

    def score_landmarks(
        self, expression: str, landmark_ids: Iterable[str]
    ) -> dict[str, float]:
        """Return the score of ``expression`` for each of the given landmarks, keyed by id.

        The score is the one :meth:`rank` gives (the cosine similarity, clipped to [0, 1]),
        from the landmark vectors this ranker already holds: only the phrase is embedded, once.
        Ids that are not on this ranker's map are left out; no ``min_similarity`` check is
        made (the caller applies it). SPG uses this to score the landmarks near a reference
        landmark that are not among the phrase's text top k.
        """
        indices = [self._index_of[i] for i in dict.fromkeys(landmark_ids) if i in self._index_of]
        if not indices:
            return {}
        scores = self.similarities(" ".join(str(expression).split()))
        return {self._ids[index]: float(np.clip(scores[index], 0.0, 1.0)) for index in indices}

    def rank(self, expression: str, top_k: int = DEFAULT_TOP_K) -> list[Candidate]:
        """Return the ``top_k`` landmarks most similar to ``expression``, best first.

        Raises NoLandmarkMatchError when the map is empty or the best similarity is below
        ``min_similarity``; the message names the closest landmarks.
        """
        where = f"map {self.map_name!r}" if self.map_name else "the map"
        text = " ".join(str(expression).split())
        if not text:
            raise NoLandmarkMatchError(
                "the referring expression is empty; name a landmark, e.g. 'the bakery'"
            )
        if not self.landmarks:
            raise NoLandmarkMatchError(
                f"{where} has no landmarks, so nothing matches {text!r}; load a map with landmarks"
            )
        scores = self.similarities(text)
        order = sorted(
            range(len(scores)), key=lambda index: (-float(scores[index]), self._ids[index])
        )
        best = float(scores[order[0]])
        if best < self.min_similarity:
            closest = ", ".join(
                f"{self._ids[index]} {float(scores[index]):.2f}" for index in order[:3]
            )
            raise NoLandmarkMatchError(
                f"no landmark in {where} matches {text!r} (closest: {closest}; the minimum "
                f"similarity is {self.min_similarity:.2f}); name a landmark of the map by its "
                "name or its kind, e.g. 'the supermarket'"
            )
        count = max(1, int(top_k)) if top_k else DEFAULT_TOP_K
        return [
            Candidate(self._ids[index], float(np.clip(scores[index], 0.0, 1.0)))
            for index in order[:count]
        ]

    def rank_many(
        self, expressions: Sequence[str], top_k: int = DEFAULT_TOP_K
    ) -> list[list[Candidate]]:
        """Return :meth:`rank` of each expression, in order."""
        return [self.rank(expression, top_k) for expression in expressions]
