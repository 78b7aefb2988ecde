"""SPG, spatial predicate grounding: choose each symbol's landmark from the REG candidates.

For a predicate with a relation, every (figure candidate, ground candidate[, second ground
candidate]) combination whose positions satisfy the relation geometrically
(:func:`lang2ltl2_grounding.core.relations.satisfies`) is scored by the product of the REG
scores; the figure of the best combination is chosen. A predicate without a relation takes
the top figure candidate. The relation is first brought to its canonical name; an unknown
phrase goes to the most similar known relation by embedding similarity.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from lang2ltl2_grounding.core.errors import NoLandmarkMatchError, SpatialRelationError
from lang2ltl2_grounding.core.relations import (
    DEFAULT_MAX_DISTANCE_M,
    VIEWPOINT_RELATIONS,
    RelationResolver,
    ground_count,
    satisfies,
)
from lang2ltl2_grounding.core.types import Candidate, SpatialPredicate, SymbolGrounding

if TYPE_CHECKING:
    from semantic_map.core.model import Landmark

    from lang2ltl2_grounding.core.embeddings import TextEmbedder

__all__ = ["SpatialPredicateGrounder", "ground_predicate"]


def ground_predicate(
    predicate: SpatialPredicate,
    figure_candidates: Sequence[Candidate],
    ground_candidates: Sequence[Sequence[Candidate]],
    landmarks: Mapping[str, Landmark] | Sequence[Landmark],
    robot_xy: tuple[float, float],
    max_distance_m: float = DEFAULT_MAX_DISTANCE_M,
    resolver: RelationResolver | None = None,
    embedder: TextEmbedder | None = None,
) -> SymbolGrounding:
    """Return the grounding of ``predicate.symbol``.

    Args:
        predicate: the parsed referring expression (relation, figure, grounds).
        figure_candidates: REG candidates for the figure phrase, best first.
        ground_candidates: REG candidates for each ground phrase, in ``predicate.grounds``
            order.
        landmarks: the map's landmarks (``SemanticMap.landmarks`` or a list), for positions.
        robot_xy: robot position in the map frame; viewpoint relations depend on it.
        max_distance_m: the largest figure-to-ground distance that satisfies a relation.
        resolver: maps the relation phrase to a canonical relation.
        embedder: when no resolver is given, unknown relation phrases go to the most similar
            known relation by this embedder; with neither, only known phrasings are accepted.

    Returns:
        The chosen landmark, its score (the product of REG scores for relations) and the
        candidates that satisfied the relation, best first.

    Raises:
        NoLandmarkMatchError: there is no figure candidate at all.
        SpatialRelationError: the relation is unknown, has the wrong number of grounds, or no
            candidate combination satisfies it.

    """
    by_id = _landmarks_by_id(landmarks)
    if not figure_candidates:
        raise NoLandmarkMatchError(
            f"no landmark candidate for {predicate.figure or predicate.expression!r}; name a "
            "landmark of the map"
        )
    if not predicate.relation:
        best = figure_candidates[0]
        return SymbolGrounding(
            symbol=predicate.symbol,
            expression=predicate.expression,
            landmark_id=best.landmark_id,
            score=float(best.score),
            candidates=tuple(figure_candidates),
        )
    relation = (resolver or _resolver_for(embedder)).resolve(
        predicate.relation, grounds=len(ground_candidates) or None
    )
    expected = ground_count(relation)
    if len(ground_candidates) != expected:
        raise SpatialRelationError(
            f"{predicate.expression!r}: the relation {relation!r} takes {expected} reference "
            f"landmark(s) but {len(ground_candidates)} candidate list(s) were given; "
            + ("say 'between X and Y'" if expected == 2 else "name one reference landmark")
        )
    best_by_figure: dict[str, float] = {}
    for figure in figure_candidates:
        figure_landmark = by_id.get(figure.landmark_id)
        if figure_landmark is None:
            continue
        for grounds, ground_score in _ground_combinations(ground_candidates, by_id):
            if figure.landmark_id in {ground.id for ground in grounds}:
                continue
            if not satisfies(
                relation,
                (figure_landmark.x, figure_landmark.y),
                [(ground.x, ground.y) for ground in grounds],
                robot_xy,
                max_distance_m,
            ):
                continue
            score = float(figure.score) * ground_score
            if score > best_by_figure.get(figure.landmark_id, float("-inf")):
                best_by_figure[figure.landmark_id] = score
    if not best_by_figure:
        grounds_text = " and ".join(repr(ground) for ground in predicate.grounds)
        viewpoint = (
            f" as seen from the robot at ({robot_xy[0]:.1f}, {robot_xy[1]:.1f})"
            if relation in VIEWPOINT_RELATIONS
            else ""
        )
        raise SpatialRelationError(
            f"no landmark matching {predicate.figure!r} is {relation} {grounds_text}{viewpoint} "
            f"within {max_distance_m:g} m (checked {len(figure_candidates)} figure and "
            f"{sum(len(c) for c in ground_candidates)} reference candidates); check the "
            "relation or describe the landmarks differently"
        )
    ranked = sorted(best_by_figure.items(), key=lambda item: (-item[1], item[0]))
    candidates = tuple(Candidate(landmark_id, score) for landmark_id, score in ranked)
    return SymbolGrounding(
        symbol=predicate.symbol,
        expression=predicate.expression,
        landmark_id=candidates[0].landmark_id,
        score=candidates[0].score,
        candidates=candidates,
    )


class SpatialPredicateGrounder:
    """SPG over one map: the callable the grounding pipeline uses.

    Args:
        landmarks: the map's landmarks (``SemanticMap.landmarks`` or a list).
        embedder: maps unknown relation phrases to known relations; optional.
        max_distance_m: the largest figure-to-ground distance (50 m outdoors, 2 m indoors).

    """

    def __init__(
        self,
        landmarks: Mapping[str, Landmark] | Sequence[Landmark],
        embedder: TextEmbedder | None = None,
        max_distance_m: float = DEFAULT_MAX_DISTANCE_M,
    ) -> None:
        if max_distance_m <= 0:
            raise ValueError(f"max_distance_m must be positive, got {max_distance_m}")
        self.landmarks = _landmarks_by_id(landmarks)
        self.max_distance_m = float(max_distance_m)
        self.resolver = RelationResolver(embedder)

    def __call__(
        self,
        predicate: SpatialPredicate,
        figure_candidates: Sequence[Candidate],
        ground_candidates: Sequence[Sequence[Candidate]],
        robot_xy: tuple[float, float],
    ) -> SymbolGrounding:
        """Return the grounding of one predicate (see :func:`ground_predicate`)."""
        return ground_predicate(
            predicate,
            figure_candidates,
            ground_candidates,
            self.landmarks,
            robot_xy,
            self.max_distance_m,
            self.resolver,
        )


_RESOLVERS: dict[int, tuple[object, RelationResolver]] = {}


def _resolver_for(embedder: TextEmbedder | None) -> RelationResolver:
    """Return a resolver for the embedder, kept so relation phrases are embedded once."""
    key = id(embedder)
    cached = _RESOLVERS.get(key)
    if cached is None or cached[0] is not embedder:
        cached = (embedder, RelationResolver(embedder))
        _RESOLVERS[key] = cached
    return cached[1]


def _landmarks_by_id(
    landmarks: Mapping[str, Landmark] | Sequence[Landmark],
) -> dict[str, Landmark]:
    """Return the landmarks keyed by id, whichever container they came in."""
    if isinstance(landmarks, Mapping):
        return {landmark.id: landmark for landmark in landmarks.values()}
    return {landmark.id: landmark for landmark in landmarks}


def _ground_combinations(
    ground_candidates: Sequence[Sequence[Candidate]], by_id: Mapping[str, Landmark]
) -> list[tuple[tuple[Landmark, ...], float]]:
    """Return every combination of ground landmarks (distinct) with its score product."""
    combinations: list[tuple[tuple[Landmark, ...], float]] = [((), 1.0)]
    for candidates in ground_candidates:
        extended = []
        for chosen, score in combinations:
            for candidate in candidates:
                landmark = by_id.get(candidate.landmark_id)
                if landmark is None or any(landmark.id == other.id for other in chosen):
                    continue
                extended.append(((*chosen, landmark), score * float(candidate.score)))
        combinations = extended
    return combinations
