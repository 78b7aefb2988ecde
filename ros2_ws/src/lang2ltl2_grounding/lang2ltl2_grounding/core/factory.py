"""Build a grounding pipeline from backend choices: one place for the wiring of the steps."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from semantic_map.core.model import SemanticMap

from lang2ltl2_grounding.core.pipeline import DEFAULT_AMBIGUITY_MARGIN, GroundingPipeline

__all__ = ["BackendChoice", "build_pipeline"]


@dataclass(frozen=True)
class BackendChoice:
    """Which backend each learned step uses ("embedded" or "remote"), with its options."""

    srer: str = "embedded"
    lt: str = "embedded"
    embeddings: str = "embedded"
    options: dict[str, dict[str, Any]] = field(default_factory=dict)


def build_pipeline(
    semantic_map: SemanticMap,
    backends: BackendChoice | None = None,
    top_k: int = 10,
    max_distance_m: float = 50.0,
    cache_dir: str | None = None,
    spatial_search: bool = True,
    ambiguity_margin: float = DEFAULT_AMBIGUITY_MARGIN,
) -> GroundingPipeline:
    """Return a GroundingPipeline over the map with the chosen backends.

    ``cache_dir`` is the landmark embedding cache's folder: None (default) for
    ``$LANG2LTL2_CACHE_DIR`` or ``~/.cache/lang2ltl2/embeddings``, ``""`` for no cache.
    ``spatial_search``: SPG also takes the landmarks near the ground candidates as figure
    candidates, scored by the same ranker (see :mod:`lang2ltl2_grounding.core.spg`).
    ``ambiguity_margin``: candidates within it of a chosen landmark's score are listed as
    that grounding's alternatives.
    """
    from lang2ltl2_grounding.core.acceptance import names_with_symbols
    from lang2ltl2_grounding.core.embeddings import make_embedder, open_embedding_cache
    from lang2ltl2_grounding.core.lt.translator import make_translator
    from lang2ltl2_grounding.core.reg import LandmarkRanker
    from lang2ltl2_grounding.core.spg import SpatialPredicateGrounder
    from lang2ltl2_grounding.core.srer import make_recognizer

    choice = backends or BackendChoice()
    embedder = make_embedder(choice.embeddings, **choice.options.get("embeddings", {}))
    landmarks = list(semantic_map.landmarks.values())
    recognizer = make_recognizer(choice.srer, **choice.options.get("srer", {}))
    names = [landmark.name for landmark in landmarks if landmark.name]
    use_names = getattr(recognizer, "use_landmark_names", None)  # optional for a recognizer
    if use_names is not None:
        use_names(names)
    ranker = LandmarkRanker(landmarks, embedder, map_name=semantic_map.name,
                            cache=open_embedding_cache(cache_dir))
    return GroundingPipeline(
        recognizer=recognizer,
        translator=make_translator(choice.lt, **choice.options.get("lt", {})),
        ranker=ranker,
        grounder=SpatialPredicateGrounder(
            landmarks, embedder, max_distance_m, scorer=ranker if spatial_search else None),
        map_name=semantic_map.name,
        top_k=top_k,
        ambiguity_margin=ambiguity_margin,
        symbol_names=names_with_symbols(names),
    )

