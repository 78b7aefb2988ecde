"""SPG (core/spg.py): choosing landmarks from REG candidates by relation geometry."""

from __future__ import annotations

import pytest
from lang2ltl2_grounding.core.errors import NoLandmarkMatchError, SpatialRelationError
from lang2ltl2_grounding.core.spg import SpatialPredicateGrounder, ground_predicate
from lang2ltl2_grounding.core.types import Candidate, SpatialPredicate
from semantic_map.core.model import Landmark


def _landmark(landmark_id: str, x: float, y: float) -> Landmark:
    return Landmark(landmark_id, landmark_id.replace("_", " "), {}, x, y, f"wp_{landmark_id}")


#: A bakery at the origin, cars around it, a cafe 20 m east.
LANDMARKS = {
    lm.id: lm
    for lm in [
        _landmark("bakery", 0.0, 0.0),
        _landmark("red_car_east", 10.0, 0.0),
        _landmark("red_car_west", -10.0, 0.0),
        _landmark("red_car_north", 0.0, 10.0),
        _landmark("red_car_far_east", 80.0, 0.0),
        _landmark("cafe", 20.0, 0.0),
        _landmark("bench_middle", 10.0, 2.0),
    ]
}
ROBOT_SOUTH = (0.0, -20.0)
ROBOT_NORTH = (0.0, 20.0)

CARS = [
    Candidate("red_car_west", 0.9),
    Candidate("red_car_east", 0.8),
    Candidate("red_car_north", 0.7),
    Candidate("red_car_far_east", 0.95),
]
BAKERY = [Candidate("bakery", 0.9), Candidate("cafe", 0.3)]


def _predicate(relation: str, grounds: tuple[str, ...] = ("bakery",)) -> SpatialPredicate:
    expression = f"the red car {relation} the bakery"
    return SpatialPredicate("a", expression, relation, "red car", grounds)


@pytest.mark.parametrize(
    ("relation", "robot", "expected"),
    [
        ("right of", ROBOT_SOUTH, "red_car_east"),
        ("right of", ROBOT_NORTH, "red_car_west"),
        ("left of", ROBOT_SOUTH, "red_car_west"),
        ("left of", ROBOT_NORTH, "red_car_east"),
        ("behind", ROBOT_SOUTH, "red_car_north"),
        ("in front of", ROBOT_NORTH, "red_car_north"),
        ("east of", ROBOT_SOUTH, "red_car_east"),
        ("east of", ROBOT_NORTH, "red_car_east"),
        ("north of", ROBOT_SOUTH, "red_car_north"),
        ("near", ROBOT_SOUTH, "red_car_west"),
        ("to the right of", ROBOT_SOUTH, "red_car_east"),
    ],
)
def test_chooses_the_figure_satisfying_the_relation(
    relation: str, robot: tuple[float, float], expected: str
) -> None:
    grounding = ground_predicate(_predicate(relation), CARS, [BAKERY], LANDMARKS, robot)
    assert grounding.landmark_id == expected
    assert grounding.symbol == "a"
    assert grounding.candidates[0].landmark_id == expected
    # The far car scores best in REG but is 80 m from the bakery: never chosen.
    assert "red_car_far_east" not in {c.landmark_id for c in grounding.candidates}


def test_score_is_the_product_of_figure_and_ground_scores() -> None:
    grounding = ground_predicate(_predicate("right of"), CARS, [BAKERY], LANDMARKS, ROBOT_SOUTH)
    assert grounding.score == pytest.approx(0.8 * 0.9)
    scores = [c.score for c in grounding.candidates]
    assert scores == sorted(scores, reverse=True)


def test_the_distance_limit_is_a_parameter() -> None:
    # East of the cafe (x > 20): only the far car, 60 m from the cafe.
    with pytest.raises(SpatialRelationError):
        ground_predicate(_predicate("east of"), CARS, [[Candidate("cafe", 0.9)]], LANDMARKS,
                         ROBOT_SOUTH)
    grounding = ground_predicate(
        _predicate("east of"), CARS, [[Candidate("cafe", 0.9)]], LANDMARKS, ROBOT_SOUTH,
        max_distance_m=70.0)
    assert grounding.landmark_id == "red_car_far_east"


def test_between_uses_both_grounds() -> None:
    predicate = SpatialPredicate("b", "the bench between the bakery and the cafe", "between",
                                 "bench", ("bakery", "cafe"))
    figures = [Candidate("red_car_north", 0.9), Candidate("bench_middle", 0.6)]
    grounding = ground_predicate(
        predicate, figures, [[Candidate("bakery", 0.9)], [Candidate("cafe", 0.8)]], LANDMARKS,
        ROBOT_SOUTH)
    assert grounding.landmark_id == "bench_middle"
    assert grounding.score == pytest.approx(0.6 * 0.9 * 0.8)


def test_predicate_without_relation_takes_the_top_candidate() -> None:
    predicate = SpatialPredicate("c", "the bakery", "", "the bakery", ())
    grounding = ground_predicate(predicate, BAKERY, [], LANDMARKS, ROBOT_SOUTH)
    assert (grounding.landmark_id, grounding.score) == ("bakery", 0.9)
    assert grounding.candidates == tuple(BAKERY)


def test_no_satisfying_pair_names_the_relation_and_phrases() -> None:
    cars = [Candidate("red_car_west", 0.9)]
    with pytest.raises(SpatialRelationError) as raised:
        ground_predicate(_predicate("right of"), cars, [BAKERY], LANDMARKS, ROBOT_SOUTH)
    message = str(raised.value)
    assert "'red car'" in message and "right of" in message and "'bakery'" in message
    assert "robot at (0.0, -20.0)" in message and "50 m" in message


def test_figure_is_never_its_own_ground() -> None:
    predicate = SpatialPredicate("a", "the cafe near the cafe", "near", "cafe", ("cafe",))
    with pytest.raises(SpatialRelationError):
        ground_predicate(predicate, [Candidate("cafe", 0.9)], [[Candidate("cafe", 0.9)]],
                         LANDMARKS, ROBOT_SOUTH)


def test_errors_for_missing_candidates_and_bad_ground_counts() -> None:
    with pytest.raises(NoLandmarkMatchError):
        ground_predicate(_predicate("near"), [], [BAKERY], LANDMARKS, ROBOT_SOUTH)
    with pytest.raises(SpatialRelationError, match="between X and Y"):
        ground_predicate(_predicate("between"), CARS, [BAKERY], LANDMARKS, ROBOT_SOUTH)
    with pytest.raises(SpatialRelationError, match="unknown spatial relation"):
        ground_predicate(_predicate("atop"), CARS, [BAKERY], LANDMARKS, ROBOT_SOUTH)


class _KeywordEmbedder:
    """A tiny deterministic embedder: one dimension per keyword (tests only)."""

    KEYWORDS = ("left", "right", "north", "south", "east", "west", "near", "front", "behind")

    def embed(self, texts):  # noqa: ANN001, ANN201 - protocol method
        import numpy as np

        rows = np.array([[1.0 + 0.0 * i if k in t else 0.0 for i, k in enumerate(self.KEYWORDS)]
                         + [0.01] for t in texts], dtype=np.float32)
        return rows / np.linalg.norm(rows, axis=1, keepdims=True)


def test_unknown_relation_goes_to_the_most_similar_known_one() -> None:
    grounder = SpatialPredicateGrounder(LANDMARKS, _KeywordEmbedder())
    grounding = grounder(_predicate("on the far right flank of"), CARS, [BAKERY], ROBOT_SOUTH)
    assert grounding.landmark_id == "red_car_east"
    assert grounder.resolver.resolve("up north from") == "north of"
