"""The parameter vocabulary shared by the grounding package's nodes.

Every module node with a learned step takes the same backend parameters (DESIGN.md, "Model
backends"): ``backend`` (``embedded`` or ``remote``), and for the remote backend ``base_url``,
``model``, ``api_key_env``, ``timeout_s`` and ``max_retries``. Node configs extend
``BackendParameters`` with their own fields; ``lang2ltl2_ros.parameters.declare_config``
declares them all.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from lang2ltl2_ros.parameters import describe

from lang2ltl2_grounding.core.acceptance import (
    DEFAULT_MIN_GROUNDING_SIMILARITY,
    DEFAULT_MIN_TRANSLATION_CONFIDENCE,
    AcceptancePolicy,
)
from lang2ltl2_grounding.core.embeddings import (
    DEFAULT_CACHE_DIR,
    EmbeddingCache,
    TextEmbedder,
    open_embedding_cache,
)
from lang2ltl2_grounding.core.reg import DEFAULT_MIN_SIMILARITY, LandmarkRanker

__all__ = ["AcceptanceParameters", "BackendParameters", "RankerParameters"]


@dataclass(frozen=True)
class BackendParameters:
    """The backend choice and the remote backend's connection, common to srer, lt, reg, spg."""

    backend: str = field(default="embedded", metadata=describe(
        "'embedded' (offline, shipped model) or 'remote' (an OpenAI-compatible HTTP API)"))
    base_url: str = field(default="", metadata=describe(
        "remote: OpenAI-compatible API root with its version, e.g. http://127.0.0.1:8000/v1"))
    model: str = field(default="", metadata=describe("remote: model name on that server"))
    api_key_env: str = field(default="OPENAI_API_KEY", metadata=describe(
        "remote: environment variable holding the API key (its value is never logged)"))
    timeout_s: float = field(default=30.0, metadata=describe(
        "remote: seconds to wait for one HTTP request"))
    max_retries: int = field(default=3, metadata=describe(
        "remote: retries with exponential backoff on connection errors, 429 and 5xx"))

    def remote_options(self) -> dict[str, Any]:
        """Return the remote backend's keyword options (make_recognizer, make_embedder, ...)."""
        return {"base_url": self.base_url, "model": self.model, "api_key_env": self.api_key_env,
                "timeout_s": self.timeout_s, "max_retries": self.max_retries}


@dataclass(frozen=True)
class RankerParameters(BackendParameters):
    """How a node ranks the map's landmarks for a phrase.

    Shared by the reg node and the spg node's spatial search, which must score as reg does
    and reads reg's embedding cache.
    """

    min_similarity: float = field(default=DEFAULT_MIN_SIMILARITY, metadata=describe(
        "best cosine similarity below which a phrase matches no landmark (spg: a landmark "
        "near a ground scoring below it is no figure candidate)"))
    text_mode: str = field(default="both", metadata=describe(
        "landmark texts embedded: both (OSM text and captions), text, description"))
    cache_dir: str = field(default=DEFAULT_CACHE_DIR, metadata=describe(
        "landmark embedding cache folder ($LANG2LTL2_CACHE_DIR overrides the default); "
        "'' = no cache"))

    def embedding_cache(self, warn: Any = None) -> EmbeddingCache | None:
        """Return the cache in ``cache_dir`` (None when turned off); ``warn`` logs problems."""
        return open_embedding_cache(self.cache_dir, warn=warn)

    def landmark_ranker(self, semantic_map: Any, embedder: TextEmbedder,
                        cache: EmbeddingCache | None) -> LandmarkRanker:
        """Return the ranker over a map's landmarks with these parameters."""
        return LandmarkRanker(
            semantic_map.landmarks, embedder, min_similarity=self.min_similarity,
            map_name=semantic_map.name, text_mode=self.text_mode, cache=cache)


@dataclass(frozen=True)
class AcceptanceParameters:
    """When the grounding node stands behind a command (core/acceptance.py); else it refuses.

    The thresholds' defaults are calibrated on held-out data
    (``python -m lang2ltl2_eval.acceptance_calibration`` prints the calibration).
    """

    min_translation_confidence: float = field(
        default=DEFAULT_MIN_TRANSLATION_CONFIDENCE, metadata=describe(
            "refuse a command whose lifted translation's confidence is below this (0: any)"))
    min_grounding_similarity: float = field(
        default=DEFAULT_MIN_GROUNDING_SIMILARITY, metadata=describe(
            "refuse a command with a phrase, or a symbol's chosen landmark, scoring below "
            "this similarity (a relation: the geometric mean of its phrases'; 0: any)"))
    require_verb: bool = field(default=True, metadata=describe(
        "refuse a command without a verb outside its places (word soup, 'a then b')"))
    require_word_phrases: bool = field(default=True, metadata=describe(
        "refuse a command whose places are not phrases of it made of words (stray symbols)"))

    def acceptance_policy(self) -> AcceptancePolicy:
        """Return the core's acceptance policy with these parameters."""
        return AcceptancePolicy(
            min_translation_confidence=self.min_translation_confidence,
            min_grounding_similarity=self.min_grounding_similarity,
            require_verb=self.require_verb, require_word_phrases=self.require_word_phrases)
