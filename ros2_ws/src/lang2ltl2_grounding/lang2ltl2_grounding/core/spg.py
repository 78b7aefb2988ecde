"""SPG, spatial predicate grounding: choose each symbol's landmark from the REG candidates.

For a predicate with a relation, every (figure candidate, ground candidate[, second ground
candidate]) combination whose positions satisfy the relation geometrically
(:func:`lang2ltl2_grounding.core.relations.satisfies`) is scored by the product of the REG
scores; the figure of the best combination is chosen. A predicate without a relation takes
the top figure candidate. The relation is first brought to its canonical name; an unknown
phrase goes to the most similar known relation by embedding similarity.

Spatial search (issue 23): the figure candidates are not only REG's text top k. Given a
``scorer`` (the map's :class:`~lang2ltl2_grounding.core.reg.LandmarkRanker`), every landmark
within ``max_distance_m`` of a ground candidate (for "between", of the strip between two
ground candidates), found in a k-d tree of the landmark positions (:class:`LandmarkIndex`,
built once per map), joins the figure candidates with its REG score for the figure phrase
(:meth:`LandmarkRanker.score_landmarks`: the cosine similarity clipped to [0, 1], from the
cached landmark vectors). Floor: such a nearby landmark scoring below the ranker's
``min_similarity`` is not a candidate, so "the hotel" never grounds to a bakery because the
bakery is east; REG's own top k keep their scores as they are. Score of a combination:
figure score x the product of its ground scores; each figure keeps its best combination; ties
go to the smaller landmark id. The result's candidates are the figures satisfying the
relation, best first, as many as REG gave figure candidates.

A predicate without a figure ("the east of the station", SRER's figure ``""``) names a place:
its candidates are every landmark within ``max_distance_m`` of a ground candidate, scored
1 / (1 + distance to the nearest ground / ``max_distance_m``), so the landmark satisfying the
relation nearest its ground is chosen (REG's figure candidates are not used).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Protocol

import numpy as np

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

__all__ = ["FigureScorer", "LandmarkIndex", "SpatialPredicateGrounder", "ground_predicate"]


class FigureScorer(Protocol):
    """Scores a phrase against chosen landmarks: the map's ``LandmarkRanker``."""

    min_similarity: float

    def score_landmarks(
        self, expression: str, landmark_ids: Iterable[str]
    ) -> Mapping[str, float]:
        """Return the REG score of ``expression`` for each known id among ``landmark_ids``."""
        ...


class LandmarkIndex:
    """The map's landmark positions in a k-d tree (``scipy.spatial.cKDTree``), built once.

    Args:
        landmarks: the map's landmarks (``SemanticMap.landmarks`` or a list).

    """

    def __init__(self, landmarks: Mapping[str, Landmark] | Iterable[Landmark]) -> None:
        from scipy.spatial import cKDTree

        items = list(landmarks.values() if isinstance(landmarks, Mapping) else landmarks)
        self.ids: tuple[str, ...] = tuple(landmark.id for landmark in items)
        positions = np.array([(landmark.x, landmark.y) for landmark in items], dtype=float)
        self._tree = cKDTree(positions.reshape(-1, 2)) if items else None

    def within(self, xy: tuple[float, float], radius_m: float) -> list[str]:
        """Return the ids of the landmarks at most ``radius_m`` from ``xy``, in map order."""
        if self._tree is None:
            return []
        return [self.ids[i] for i in sorted(self._tree.query_ball_point(xy, radius_m))]


def ground_predicate(
    predicate: SpatialPredicate,
    figure_candidates: Sequence[Candidate],
    ground_candidates: Sequence[Sequence[Candidate]],
    landmarks: Mapping[str, Landmark] | Sequence[Landmark],
    robot_xy: tuple[float, float],
    max_distance_m: float = DEFAULT_MAX_DISTANCE_M,
    resolver: RelationResolver | None = None,
    embedder: TextEmbedder | None = None,
    *,
    scorer: FigureScorer | None = None,
    index: LandmarkIndex | None = None,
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
        scorer: the map's landmark ranker; given, the landmarks near the ground candidates
            join the figure candidates (spatial search, see the module docstring); None: REG's
            figure candidates only.
        index: the landmark positions' k-d tree for the spatial search; None: built here.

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
    combinations = _ground_combinations(ground_candidates, by_id)
    nearby: list[Candidate] = []
    if not predicate.figure:
        # No figure ("the east of the station"): a place there; any landmark satisfying the
        # relation will do, the nearest to a ground candidate best.
        figure_candidates = _places_near(
            combinations, index if index is not None else LandmarkIndex(by_id.values()),
            by_id, max_distance_m)
    elif scorer is not None:
        nearby = _nearby_figures(
            predicate.figure or predicate.expression, figure_candidates, combinations,
            scorer, index if index is not None else LandmarkIndex(by_id.values()),
            max_distance_m,
        )
    best_by_figure: dict[str, float] = {}
    for figure in (*figure_candidates, *nearby):
        figure_landmark = by_id.get(figure.landmark_id)
        if figure_landmark is None:
            continue
        for grounds, ground_score in combinations:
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
        searched = (
            f" and {len(nearby)} more near the reference candidates" if scorer is not None else ""
        )
        raise SpatialRelationError(
            f"no landmark matching {predicate.figure!r} is {relation} {grounds_text}{viewpoint} "
            f"within {max_distance_m:g} m (checked {len(figure_candidates)} figure "
            f"candidates{searched}, {sum(len(c) for c in ground_candidates)} reference "
            "candidates); check the relation or describe the landmarks differently"
        )
    ranked = sorted(best_by_figure.items(), key=lambda item: (-item[1], item[0]))
    candidates = tuple(
        Candidate(landmark_id, score)
        for landmark_id, score in ranked[: max(len(figure_candidates), 1)]
    )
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
        scorer: the map's landmark ranker, for the spatial search of figure candidates near
            the ground candidates (the landmarks' k-d tree is built here, once); None: REG's
            figure candidates only.

    """

    def __init__(
        self,
        landmarks: Mapping[str, Landmark] | Sequence[Landmark],
        embedder: TextEmbedder | None = None,
        max_distance_m: float = DEFAULT_MAX_DISTANCE_M,
        scorer: FigureScorer | None = None,
    ) -> None:
        if max_distance_m <= 0:
            raise ValueError(f"max_distance_m must be positive, got {max_distance_m}")
        self.landmarks = _landmarks_by_id(landmarks)
        self.max_distance_m = float(max_distance_m)
        self.resolver = RelationResolver(embedder)
        self.scorer = scorer
        self.index = LandmarkIndex(self.landmarks) if scorer is not None else None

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
            scorer=self.scorer,
            index=self.index,
        )


def _nearby_figures(
    figure_phrase: str,
    figure_candidates: Sequence[Candidate],
    combinations: Sequence[tuple[tuple[Landmark, ...], float]],
    scorer: FigureScorer,
    index: LandmarkIndex,
    max_distance_m: float,
) -> list[Candidate]:
    """Return the landmarks near the ground combinations that REG did not already give.

    Near: within ``max_distance_m`` of the ground (for two grounds, of the circle around their
    segment that holds the strip ``satisfies`` checks). Each is scored by ``scorer`` for the
    figure phrase; those below ``scorer.min_similarity`` are dropped.
    """
    known = {candidate.landmark_id for candidate in figure_candidates}
    found: dict[str, None] = {}
    for grounds, _ in combinations:
        if not grounds:
            continue
        points = np.array([(ground.x, ground.y) for ground in grounds], dtype=float)
        center = points.mean(axis=0)
        radius = max_distance_m + float(np.max(np.hypot(*(points - center).T)))
        for landmark_id in index.within((float(center[0]), float(center[1])), radius):
            if landmark_id not in known:
                found[landmark_id] = None
    if not found:
        return []
    scores = scorer.score_landmarks(figure_phrase, found)
    floor = float(scorer.min_similarity)
    return [Candidate(landmark_id, score) for landmark_id, score in scores.items()
            if score >= floor]


def _places_near(
    combinations: Sequence[tuple[tuple[Landmark, ...], float]],
    index: LandmarkIndex,
    by_id: Mapping[str, Landmark],
    max_distance_m: float,
) -> list[Candidate]:
    """Return the landmarks near the ground combinations, scored 1 / (1 + d / max_distance_m).

    ``d`` is the distance to the nearest ground landmark: a figure-less expression's place is
    the landmark closest to its ground among those satisfying the relation.
    """
    distances: dict[str, float] = {}
    for grounds, _ in combinations:
        for ground in grounds:
            for landmark_id in index.within((ground.x, ground.y), max_distance_m):
                landmark = by_id[landmark_id]
                distance = float(np.hypot(landmark.x - ground.x, landmark.y - ground.y))
                distances[landmark_id] = min(distance, distances.get(landmark_id, np.inf))
    return [Candidate(landmark_id, 1.0 / (1.0 + distance / max_distance_m))
            for landmark_id, distance in sorted(distances.items())]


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
