"""The 19 spatial relations' geometry (core/relations.py), with hand-placed landmarks."""

from __future__ import annotations

import math

import pytest
from lang2ltl2_grounding.core.errors import SpatialRelationError
from lang2ltl2_grounding.core.relations import (
    CARDINAL_RELATIONS,
    NEAR_RELATIONS,
    RELATIONS,
    RelationResolver,
    lookup_relation,
    satisfies,
)

GROUND = (0.0, 0.0)
#: Robot south of the ground, looking north at it: its right hand points east.
ROBOT_SOUTH = (0.0, -20.0)
#: Robot east of the ground, looking west at it: its right hand points north.
ROBOT_EAST = (20.0, 0.0)

NORTH, SOUTH, EAST, WEST = (0.0, 10.0), (0.0, -10.0), (10.0, 0.0), (-10.0, 0.0)
NORTHEAST, NORTHWEST, SOUTHEAST, SOUTHWEST = (7.0, 7.0), (-7.0, 7.0), (7.0, -7.0), (-7.0, -7.0)


def test_there_are_nineteen_relations() -> None:
    assert len(RELATIONS) == len(set(RELATIONS)) == 19


# (relation, robot, figure position, expected)
VIEWPOINT_CASES = [
    # robot south, looking north: right = east, left = west, front = south, behind = north
    ("right of", ROBOT_SOUTH, EAST, True),
    ("right of", ROBOT_SOUTH, WEST, False),
    ("right of", ROBOT_SOUTH, NORTHEAST, True),
    ("right of", ROBOT_SOUTH, SOUTHEAST, True),
    ("right of", ROBOT_SOUTH, NORTH, False),  # on the border: neither side
    ("left of", ROBOT_SOUTH, WEST, True),
    ("left of", ROBOT_SOUTH, EAST, False),
    ("left of", ROBOT_SOUTH, SOUTHWEST, True),
    ("in front of", ROBOT_SOUTH, SOUTH, True),
    ("in front of", ROBOT_SOUTH, SOUTHEAST, True),
    ("in front of", ROBOT_SOUTH, NORTH, False),
    ("behind", ROBOT_SOUTH, NORTH, True),
    ("behind", ROBOT_SOUTH, NORTHWEST, True),
    ("behind", ROBOT_SOUTH, SOUTH, False),
    ("opposite to", ROBOT_SOUTH, NORTH, True),
    ("opposite to", ROBOT_SOUTH, (3.0, 10.0), True),
    ("opposite to", ROBOT_SOUTH, (10.0, 5.0), False),  # behind, but not straight across
    ("opposite to", ROBOT_SOUTH, SOUTH, False),
    # robot east, looking west: right = north, left = south, front = east, behind = west
    ("right of", ROBOT_EAST, NORTH, True),
    ("right of", ROBOT_EAST, EAST, False),
    ("right of", ROBOT_EAST, SOUTH, False),
    ("left of", ROBOT_EAST, SOUTH, True),
    ("left of", ROBOT_EAST, NORTH, False),
    ("in front of", ROBOT_EAST, EAST, True),
    ("in front of", ROBOT_EAST, WEST, False),
    ("behind", ROBOT_EAST, WEST, True),
    ("behind", ROBOT_EAST, EAST, False),
    ("opposite to", ROBOT_EAST, WEST, True),
    ("opposite to", ROBOT_EAST, NORTH, False),
]


@pytest.mark.parametrize(("relation", "robot", "figure", "expected"), VIEWPOINT_CASES)
def test_viewpoint_relations_depend_on_the_robot(
    relation: str, robot: tuple[float, float], figure: tuple[float, float], expected: bool
) -> None:
    assert satisfies(relation, figure, [GROUND], robot) is expected


def test_right_of_follows_the_design_rule_at_every_angle() -> None:
    """DESIGN.md: right = figure vector within 180 degrees CCW of the ground vector."""
    robot = (-15.0, 8.0)
    ground_angle = math.atan2(robot[1] - GROUND[1], robot[0] - GROUND[0])
    for degrees in range(5, 360, 10):
        angle = ground_angle + math.radians(degrees)
        figure = (10 * math.cos(angle), 10 * math.sin(angle))
        assert satisfies("right of", figure, [GROUND], robot) is (degrees < 180)
        assert satisfies("left of", figure, [GROUND], robot) is (degrees > 180)
        in_front = degrees < 90 or degrees > 270
        assert satisfies("in front of", figure, [GROUND], robot) is in_front
        assert satisfies("behind", figure, [GROUND], robot) is (not in_front)


CARDINAL_CASES = [
    ("north of", NORTH, True), ("north of", NORTHEAST, True), ("north of", SOUTH, False),
    ("north of", EAST, False),
    ("south of", SOUTH, True), ("south of", SOUTHWEST, True), ("south of", NORTH, False),
    ("east of", EAST, True), ("east of", SOUTHEAST, True), ("east of", WEST, False),
    ("west of", WEST, True), ("west of", NORTHWEST, True), ("west of", EAST, False),
    ("northeast of", NORTHEAST, True), ("northeast of", NORTH, False),
    ("northeast of", (9.0, 2.0), True), ("northeast of", SOUTHEAST, False),
    ("northwest of", NORTHWEST, True), ("northwest of", NORTHEAST, False),
    ("southeast of", SOUTHEAST, True), ("southeast of", (2.0, -9.0), True),
    ("southeast of", SOUTHWEST, False),
    ("southwest of", SOUTHWEST, True), ("southwest of", WEST, False),
]


@pytest.mark.parametrize(("relation", "figure", "expected"), CARDINAL_CASES)
@pytest.mark.parametrize("robot", [ROBOT_SOUTH, ROBOT_EAST])
def test_cardinal_relations_are_absolute(
    relation: str, figure: tuple[float, float], expected: bool, robot: tuple[float, float]
) -> None:
    assert satisfies(relation, figure, [GROUND], robot) is expected


def test_every_cardinal_relation_is_tested() -> None:
    assert {case[0] for case in CARDINAL_CASES} == set(CARDINAL_RELATIONS)


@pytest.mark.parametrize("relation", NEAR_RELATIONS)
def test_near_family_is_a_distance_test(relation: str) -> None:
    for robot in (ROBOT_SOUTH, ROBOT_EAST):
        assert satisfies(relation, (30.0, 30.0), [GROUND], robot)  # 42 m
        assert not satisfies(relation, (40.0, 40.0), [GROUND], robot)  # 57 m
    assert satisfies(relation, (1.5, 0.0), [GROUND], ROBOT_SOUTH, max_distance_m=2.0)
    assert not satisfies(relation, (3.0, 0.0), [GROUND], ROBOT_SOUTH, max_distance_m=2.0)


#: A direction that satisfies each one-ground relation for the robot south of the ground.
SATISFYING_DIRECTION = {
    "left of": WEST, "right of": EAST, "in front of": SOUTH, "behind": NORTH,
    "opposite to": NORTH, "near": EAST, "next to": EAST, "adjacent to": EAST, "close to": EAST,
    "by": EAST, "north of": NORTH, "south of": SOUTH, "east of": EAST, "west of": WEST,
    "northeast of": NORTHEAST, "northwest of": NORTHWEST, "southeast of": SOUTHEAST,
    "southwest of": SOUTHWEST,
}


@pytest.mark.parametrize("relation", [r for r in RELATIONS if r != "between"])
def test_every_relation_needs_the_figure_within_the_distance_limit(relation: str) -> None:
    near = SATISFYING_DIRECTION[relation]
    far = (near[0] * 8, near[1] * 8)  # 56-80 m away, same direction
    assert satisfies(relation, near, [GROUND], ROBOT_SOUTH)
    assert not satisfies(relation, far, [GROUND], ROBOT_SOUTH)
    assert satisfies(relation, far, [GROUND], ROBOT_SOUTH, max_distance_m=100.0)


BETWEEN_CASES = [
    ((10.0, 3.0), True), ((10.0, -3.0), True), ((1.0, 0.0), True),
    ((25.0, 0.0), False), ((-2.0, 1.0), False), ((10.0, 60.0), False),
]


@pytest.mark.parametrize(("figure", "expected"), BETWEEN_CASES)
def test_between_is_the_strip_between_two_grounds(
    figure: tuple[float, float], expected: bool
) -> None:
    grounds = [(0.0, 0.0), (20.0, 0.0)]
    assert satisfies("between", figure, grounds, ROBOT_SOUTH) is expected
    assert satisfies("between", figure, list(reversed(grounds)), ROBOT_EAST) is expected


def test_wrong_ground_count_is_an_error() -> None:
    with pytest.raises(SpatialRelationError, match="between X and Y"):
        satisfies("between", EAST, [GROUND], ROBOT_SOUTH)
    with pytest.raises(SpatialRelationError, match="takes 1"):
        satisfies("near", EAST, [GROUND, NORTH], ROBOT_SOUTH)


def test_robot_on_the_ground_has_no_viewpoint() -> None:
    assert not satisfies("left of", WEST, [GROUND], GROUND)
    assert satisfies("west of", WEST, [GROUND], GROUND)


@pytest.mark.parametrize(
    ("phrase", "relation"),
    [
        ("to the left of", "left of"), ("on the right side of", "right of"),
        ("on the right-hand side of", "right of"), ("across from", "opposite to"),
        ("beside", "next to"), ("in back of", "behind"), ("to the north of", "north of"),
        ("north-east of", "northeast of"), ("north east of", "northeast of"),
        ("in between", "between"), ("close to", "close to"), ("adjacent to", "adjacent to"),
        ("by", "by"), ("near", "near"), ("ahead of", "in front of"),
        ("on the southern side of", "south of"),
    ],
)
def test_phrasings_map_to_canonical_relations(phrase: str, relation: str) -> None:
    assert lookup_relation(phrase) == relation
    assert RelationResolver().resolve(phrase.upper()) == relation


def test_unknown_phrase_without_embedder_is_an_error() -> None:
    with pytest.raises(SpatialRelationError, match="unknown spatial relation 'atop'"):
        RelationResolver().resolve("atop")


@pytest.mark.parametrize(
    ("phrase", "relation"),
    [("on the right flank of", "right of"), ("on the left flank of", "left of"),
     ("at the western edge of", "west of"), ("toward the north of", "north of"),
     ("in close proximity to", "close to"), ("at the back side of", "behind"),
     ("alongside of", "next to")],
)
def test_unknown_phrases_go_to_the_most_similar_relation(phrase: str, relation: str) -> None:
    from lang2ltl2_grounding.core.embeddings import SentenceTransformerEmbedder

    assert lookup_relation(phrase) is None
    assert RelationResolver(SentenceTransformerEmbedder()).resolve(phrase, grounds=1) == relation
