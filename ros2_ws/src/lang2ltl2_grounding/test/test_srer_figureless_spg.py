"""SPG on SRER's figure-less predicates ("the east of the station") and on ``at``."""

from __future__ import annotations

from lang2ltl2_grounding.core.spg import ground_predicate
from lang2ltl2_grounding.core.types import Candidate, SpatialPredicate
from semantic_map.core.model import Landmark


def _landmark(landmark_id: str, x: float, y: float) -> Landmark:
    return Landmark(landmark_id, landmark_id.replace("_", " "), {}, x, y, f"wp_{landmark_id}")


LANDMARKS = [_landmark("station", 0, 0), _landmark("cafe", 12, -2), _landmark("bank", 30, -3),
             _landmark("shop", -8, 0), _landmark("far_hotel", 90, 0), _landmark("museum", 3, 40)]


def test_a_figureless_expression_grounds_to_the_nearest_place_satisfying_the_relation() -> None:
    predicate = SpatialPredicate("a", "the east of the station", "east of", "", ("station",))
    # REG's candidates for the whole expression do not matter: the place is found by space.
    grounding = ground_predicate(predicate, [Candidate("shop", 0.9)],
                                 [[Candidate("station", 0.8)]], LANDMARKS, (0.0, -20.0))
    assert grounding.landmark_id == "cafe"
    assert [c.landmark_id for c in grounding.candidates] == ["cafe", "bank", "museum"]


def test_figureless_west_and_north() -> None:
    west = SpatialPredicate("a", "the west of the station", "west of", "", ("station",))
    north = SpatialPredicate("a", "the north side of the station", "north of", "", ("station",))
    ground = [[Candidate("station", 0.8)]]
    assert ground_predicate(west, [Candidate("cafe", 1)], ground, LANDMARKS,
                            (0.0, -20.0)).landmark_id == "shop"
    assert ground_predicate(north, [Candidate("cafe", 1)], ground, LANDMARKS,
                            (0.0, -20.0)).landmark_id == "museum"


def test_at_takes_only_the_figure_close_to_its_ground() -> None:
    predicate = SpatialPredicate("a", "the cafe at the station", "at", "cafe", ("station",))
    figures = [Candidate("bank", 0.9), Candidate("cafe", 0.7)]
    grounding = ground_predicate(predicate, figures, [[Candidate("station", 0.8)]], LANDMARKS,
                                 (0.0, -20.0))
    assert grounding.landmark_id == "cafe"  # the bank is 30 m away: near, not at
