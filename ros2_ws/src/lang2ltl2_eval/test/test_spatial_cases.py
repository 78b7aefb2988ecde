"""The generated spatial evaluation cases and the geometry that decides their truth."""

from __future__ import annotations

import math
import random

import pytest
from lang2ltl2_eval.spatial import geometry
from lang2ltl2_eval.spatial.cases import read_cases, write_cases
from lang2ltl2_eval.spatial.generate import MapIndex, generate_cases
from lang2ltl2_eval.spatial.phrasing import RELATION_PHRASINGS, category_phrases, key
from lang2ltl2_grounding.core import relations
from lang2ltl2_grounding.core.lt.text import SYMBOLS, tokenize
from lang2ltl2_ltl.spot_adapter import are_equivalent, rename_propositions
from semantic_map.core.cities import build_city

CITIES = ("city1", "city2", "city3", "city4")


@pytest.fixture(scope="module")
def maps(tmp_path_factory):
    folder = tmp_path_factory.mktemp("maps")
    return {city: build_city(city, folder / city) for city in CITIES}


@pytest.fixture(scope="module")
def indexes(maps):
    return {city: MapIndex(semantic_map) for city, semantic_map in maps.items()}


@pytest.fixture(scope="module")
def seed0(maps, indexes):
    return {city: generate_cases(maps[city], city, 0, index=indexes[city]) for city in CITIES}


def test_same_seed_same_cases(maps, seed0):
    again = generate_cases(maps["city2"], "city2", 0)  # a fresh index
    assert [c.to_json() for c in again] == [c.to_json() for c in seed0["city2"]]
    other = generate_cases(maps["city2"], "city2", 1, limit=20)
    assert [c.command for c in other] != [c.command for c in seed0["city2"][:20]]
    assert all(c.id.startswith("city2-s1-") for c in other)


@pytest.mark.parametrize("city", CITIES)
def test_every_expression_is_true_and_unique(city, seed0, indexes):
    index = indexes[city]
    cases = seed0[city]
    assert len(cases) > 100
    for case in cases:
        assert case.robot_xy == index.robot_xy
        figures = [e.figure_landmark for e in case.expressions]
        assert len(set(figures)) == len(figures), case.id
        assert are_equivalent(case.ltl, rename_propositions(case.lifted_ltl, case.groundings))
        for expression in case.expressions:
            assert expression.text.lower() in case.command.lower()
            figure = index.position[expression.figure_landmark]
            assert figure in index.denotation(expression.figure), (case.id, expression)
            if not expression.relation:
                assert index.denotation(expression.figure) == {figure}, (case.id, expression)
                continue
            grounds = [index.position[g] for g in expression.ground_landmarks]
            assert len(grounds) == geometry.grounds_needed(expression.relation)
            for phrase, ground in zip(expression.grounds, grounds, strict=True):
                assert index.denotation(phrase) == {ground}, (case.id, phrase)
            # The one exact answer, with margins: robust to small changes of the geometry.
            assert index.answers(expression.relation, expression.figure, grounds) == [figure]
            assert index.is_unique_answer(expression.relation, key(expression.figure), figure,
                                          grounds), (case.id, expression)


def test_city4_covers_every_relation_and_modality(seed0):
    expressions = [e for case in seed0["city4"] for e in case.expressions]
    assert {e.relation for e in expressions if e.relation} == set(relations.RELATIONS)
    assert {e.modality for e in expressions} == {"name", "tag", "image"}
    assert {m for e in expressions for m in e.ground_modalities} == {"name", "tag", "image"}
    assert any(not e.relation for e in expressions)
    counts = {n: sum(len(c.expressions) == n for c in seed0["city4"]) for n in range(1, 6)}
    assert all(counts.values()), counts


def test_cases_round_trip(tmp_path, seed0):
    cases = seed0["city3"]
    path = tmp_path / "cases.jsonl"
    assert write_cases(path, cases) == len(cases)
    assert list(read_cases(path)) == cases


@pytest.mark.parametrize("city", CITIES)
def test_no_symbol_letter_left_in_a_command(city, seed0):
    for case in seed0[city]:
        assert not set(tokenize(case.command)) & set(SYMBOLS), case.command


def test_phrasing_table_covers_the_relations():
    assert tuple(RELATION_PHRASINGS) == geometry.RELATION_NAMES
    assert set(geometry.RELATION_NAMES) == set(relations.RELATIONS)
    for phrasings in RELATION_PHRASINGS.values():
        assert phrasings and len(set(phrasings)) == len(phrasings)


def test_category_phrases():
    describing, could = category_phrases({"amenity": "restaurant", "cuisine": "korean"})
    assert describing == ["korean restaurant", "restaurant"]
    _, fast_food = category_phrases({"amenity": "fast_food", "cuisine": "coffee_shop"})
    assert {"restaurant", "cafe", "coffee shop"} <= fast_food
    assert category_phrases({"object": "bicycle", "colour": "red"}) == ([], set())


# --- geometry ----------------------------------------------------------------------------------

ROBOT_SOUTH = (0.0, -100.0)  # the robot due south of a ground at the origin, looking north


@pytest.mark.parametrize(("relation", "figure", "expected"), [
    ("right of", (20.0, 5.0), True), ("right of", (-20.0, 5.0), False),
    ("left of", (-20.0, 5.0), True), ("left of", (20.0, -5.0), False),
    ("in front of", (5.0, -20.0), True), ("in front of", (5.0, 20.0), False),
    ("behind", (5.0, 20.0), True), ("behind", (5.0, -20.0), False),
    ("opposite to", (5.0, 30.0), True), ("opposite to", (30.0, 20.0), False),
    ("behind", (30.0, 20.0), True),  # behind, but outside the 90 degree "opposite" wedge
    ("right of", (60.0, 0.0), False),  # beyond 50 m
])
def test_viewpoint_relations_by_hand(relation, figure, expected):
    assert geometry.satisfies(relation, figure, [(0.0, 0.0)], ROBOT_SOUTH) is expected


def test_right_turns_with_the_robot():
    # Robot due east of the ground, looking west: its right is north.
    assert geometry.satisfies("right of", (0.0, 20.0), [(0.0, 0.0)], (100.0, 0.0))
    assert not geometry.satisfies("right of", (0.0, -20.0), [(0.0, 0.0)], (100.0, 0.0))


@pytest.mark.parametrize(("relation", "figure", "expected"), [
    ("north of", (30.0, 1.0), True), ("north of", (30.0, -1.0), False),
    ("east of", (1.0, 40.0), True), ("west of", (1.0, 40.0), False),
    ("northeast of", (20.0, 10.0), True), ("northeast of", (20.0, -1.0), False),
    ("northwest of", (-20.0, 30.0), True), ("southeast of", (20.0, -30.0), True),
    ("southwest of", (-5.0, -30.0), True), ("southwest of", (5.0, -30.0), False),
    ("south of", (0.0, -49.0), True), ("south of", (0.0, -51.0), False),
])
def test_cardinal_relations_by_hand(relation, figure, expected):
    assert geometry.satisfies(relation, figure, [(0.0, 0.0)], ROBOT_SOUTH) is expected


@pytest.mark.parametrize("relation", geometry.NEAR_FAMILY)
def test_near_family_by_hand(relation):
    assert geometry.satisfies(relation, (30.0, 40.0), [(0.0, 0.0)], ROBOT_SOUTH)  # 50 m
    assert not geometry.satisfies(relation, (30.0, 40.1), [(0.0, 0.0)], ROBOT_SOUTH)
    assert geometry.satisfies(relation, (0.0, 0.0), [(0.0, 0.0)], ROBOT_SOUTH)


def test_between_by_hand():
    grounds = [(0.0, 0.0), (100.0, 0.0)]
    assert geometry.satisfies("between", (50.0, 40.0), grounds, ROBOT_SOUTH)
    assert not geometry.satisfies("between", (50.0, 60.0), grounds, ROBOT_SOUTH)
    assert not geometry.satisfies("between", (-5.0, 0.0), grounds, ROBOT_SOUTH)
    assert not geometry.satisfies("between", (105.0, 1.0), grounds, ROBOT_SOUTH)


def test_margins_make_borders_borderline():
    ground = [(0.0, 0.0)]
    near_border = (20.0 * math.cos(math.radians(3)), 20.0 * math.sin(math.radians(3)))
    assert geometry.classify("north of", near_border, ground, ROBOT_SOUTH) == geometry.BORDERLINE
    assert geometry.classify("north of", (10.0, 20.0), ground, ROBOT_SOUTH) == \
        geometry.CLEARLY_TRUE
    assert geometry.classify("near", (0.0, 47.0), ground, ROBOT_SOUTH) == geometry.BORDERLINE
    assert geometry.classify("near", (0.0, 56.0), ground, ROBOT_SOUTH) == \
        geometry.CLEARLY_FALSE
    assert geometry.classify("north of", (0.0, -20.0), ground, ROBOT_SOUTH) == \
        geometry.CLEARLY_FALSE


def _configurations(rng: random.Random, relation: str, grid: bool):
    def point(scale: float) -> tuple[float, float]:
        if grid:  # street-grid positions: many figures due north of or level with a ground
            return (10.0 * rng.randint(-6, 6), 10.0 * rng.randint(-6, 6))
        return (rng.uniform(-scale, scale), rng.uniform(-scale, scale))

    for _ in range(1500):
        grounds = [point(80.0) for _ in range(geometry.grounds_needed(relation))]
        figure, robot = point(80.0), point(200.0)
        roll = rng.random()
        if roll < 0.03:
            figure = grounds[0]
        elif roll < 0.06:
            robot = grounds[0]
        yield figure, grounds, robot


def test_geometry_agrees_with_the_runtime_relations():
    """Our geometry against ``relations.satisfies``: every disagreement is listed."""
    rng = random.Random(22)
    disagreements = []
    checked = 0
    for relation in relations.RELATIONS:
        for grid in (False, True):
            for figure, grounds, robot in _configurations(rng, relation, grid):
                ours = geometry.satisfies(relation, figure, grounds, robot)
                theirs = relations.satisfies(relation, figure, grounds, robot)
                checked += 1
                if ours != theirs:
                    disagreements.append((relation, figure, grounds, robot, ours, theirs))
    assert checked == 19 * 2 * 1500
    assert not disagreements, "\n".join(map(str, disagreements[:20]))


# --- hand-written commands: the checker and the conversion ---------------------------------

def _record(**changes):
    record = {
        "id": "t-1", "author": "test", "city": "city1",
        "command": "Go to the bicycle northeast of the sushi restaurant, then never pass the "
                   "blue car.",
        "formula": "F red_bicycle & G !blue_car",
        "expressions": [
            {"text": "the bicycle northeast of the sushi restaurant", "landmark": "red_bicycle",
             "figure": "the bicycle", "relation": "northeast of",
             "grounds": [{"text": "the sushi restaurant", "landmark": "ruk_sushi_thai"}]},
            {"text": "the blue car", "landmark": "blue_car"}]}
    record.update(changes)
    return record


def test_handwritten_checker(tmp_path, maps, indexes):
    import json

    from lang2ltl2_eval.spatial.handwritten import check_record, load_handwritten

    index = indexes["city1"]
    assert check_record(index, _record(), "city1") == ([], [])
    wrong = _record()
    wrong["expressions"][0] = dict(wrong["expressions"][0], relation="southwest of")
    problems, _ = check_record(index, wrong, "city1")
    assert any("is not southwest of" in p for p in problems)
    ambiguous = _record(command="Go to the bicycle, then never pass the blue car.")
    ambiguous["expressions"][0] = {"text": "the bicycle", "landmark": "red_bicycle"}
    problems, _ = check_record(index, ambiguous, "city1")
    assert any("could also be ['yellow_bicycle']" in p for p in problems)
    problems, _ = check_record(index, _record(formula="F(red_bicycle"), "city1")
    assert any("does not parse" in p for p in problems)
    path = tmp_path / "test.jsonl"
    path.write_text(json.dumps(_record()) + "\n", encoding="utf-8")
    (case,) = load_handwritten(path, maps["city1"], "city1")
    assert case.lifted_command == "Go to a, then never pass b."
    assert are_equivalent(case.lifted_ltl, "F a & G !b")
    assert case.expressions[0].relation == "northeast of"
    assert case.expressions[0].modality == "image"
    assert case.groundings == {"a": "red_bicycle", "b": "blue_car"}


def test_handwritten_truth_lifts_a_repeated_mention_of_a_figure():
    from lang2ltl2_eval.spatial.handwritten import lift_truth

    kiosk = {"text": "the kiosk east of the bank", "landmark": "k1", "figure": "the kiosk",
             "relation": "east of", "grounds": [{"text": "the bank", "landmark": "b1"}]}
    hotel = {"text": "the hotel", "landmark": "h1"}
    command = ("Go to the kiosk east of the bank, then the hotel, and whenever you are at that "
               "kiosk again, come back to the Kiosk.")
    assert lift_truth(command, [kiosk, hotel], {"k1": "a", "h1": "b"}) == (
        "Go to a, then b, and whenever you are at a again, come back to a.")
    # A mention before the description, or one that two descriptions share, keeps its words.
    other = dict(kiosk, text="the kiosk west of the park", landmark="k2",
                 grounds=[{"text": "the park", "landmark": "p1"}])
    both = "Visit the kiosk east of the bank and the kiosk west of the park, then the kiosk."
    assert lift_truth(both, [kiosk, other], {"k1": "a", "k2": "b"}) == (
        "Visit a and b, then the kiosk.")
    assert lift_truth("Pass the kiosk, then the kiosk east of the bank.", [kiosk],
                      {"k1": "a"}) == "Pass the kiosk, then a."


def test_every_seed_uses_only_the_shipped_translator_s_held_out_commands(maps, indexes):
    from lang2ltl2_eval.lt.splits import utterance_split
    from lang2ltl2_eval.spatial.generate import SHIPPED_SPLIT_SEED
    from lang2ltl2_grounding.core.lt.lifted_dataset import load_dataset

    examples = load_dataset()
    held_out = {id(example) for example in utterance_split(examples, SHIPPED_SPLIT_SEED).test}
    held_out_rows = {row for row, example in enumerate(examples) if id(example) in held_out}
    seed0_rows = {case.meta["lt_row"] for case in generate_cases(
        maps["city2"], "city2", 0, index=indexes["city2"])}
    for seed in (1, 3):
        cases = generate_cases(maps["city2"], "city2", seed, index=indexes["city2"])
        assert {case.meta["lt_row"] for case in cases} <= seed0_rows <= held_out_rows
        assert all(case.meta["lt_split_seed"] == SHIPPED_SPLIT_SEED for case in cases)
        assert [c.command for c in cases] != [c.command for c in generate_cases(
            maps["city2"], "city2", 0, index=indexes["city2"])]


def test_image_references_come_from_the_builder_s_record(maps, indexes, seed0):
    from dataclasses import replace

    from lang2ltl2_eval.spatial.generate import drawn_objects
    from semantic_map.core.cities import drawn_facts

    for city in CITIES:
        semantic_map, index = maps[city], indexes[city]
        objects = [lm for lm in semantic_map.landmarks.values() if not lm.name]
        assert objects and all(lm.tags == {} and lm.captions == () for lm in objects)
        record = {i: f for i, f in drawn_facts(city).items() if f.image_kind == "object"}
        assert index.drawn == {i: {"object": f.object_kind, "colour": f.colour}
                               for i, f in record.items()}
        for landmark_id, facts in record.items():
            phrases = {d.phrase for d in index.describing[index.position[landmark_id]]}
            assert f"{facts.colour} {facts.object_kind.replace('_', ' ')}" in phrases
    image = [e for case in seed0["city4"] for e in case.expressions if e.modality == "image"]
    assert len(image) > 20
    for expression in image:  # every image reference names what the builder drew there
        facts = drawn_facts("city4")[expression.figure_landmark]
        assert facts.object_kind.replace("_", " ").split()[-1] in expression.figure.lower() or (
            facts.object_kind == "bicycle" and "bike" in expression.figure.lower()) or (
            facts.object_kind == "trash_can" and "bin" in expression.figure.lower()) or (
            facts.object_kind == "fire_hydrant" and "hydrant" in expression.figure.lower())
    # A map that is not the builder's city of that name is refused with the landmark named.
    broken = replace(maps["city1"], landmarks={
        i: lm for i, lm in maps["city1"].landmarks.items() if i != "blue_car"})
    with pytest.raises(ValueError, match="'blue_car', the map has no such landmark"):
        drawn_objects(broken)


def test_evaluation_maps_are_captioned_from_pixels(tmp_path):
    from lang2ltl2_eval.spatial.maps import load_or_build_map

    semantic_map = load_or_build_map("city1", tmp_path)
    bicycle = semantic_map.landmarks["red_bicycle"]
    assert bicycle.tags == {} and {c.source for c in bicycle.captions} == {
        "opencv:colour", "opencv:shape"}
    assert "red" in bicycle.captions[0].text and "bicycle" not in bicycle.captions[0].text
    store = semantic_map.landmarks["ruk_sushi_thai"]
    assert ("a sign reading 'Ruk Sushi & Thai'", "ocr:rapidocr") in {
        (c.text, c.source) for c in store.captions}
    assert all(c.source != "rendered" for lm in semantic_map.landmarks.values()
               for c in lm.captions)
