"""The real-position cities (auckland, blackstone): image truths from the builder's record only."""

from __future__ import annotations

from dataclasses import replace

import pytest
from lang2ltl2_eval.spatial.generate import MapIndex, build_map, drawn_objects, generate_cases
from semantic_map.core.cities import drawn_facts
from semantic_map.core.model import Caption

REAL = ("auckland", "blackstone")


@pytest.fixture(scope="module")
def maps(tmp_path_factory):
    folder = tmp_path_factory.mktemp("real_maps")
    return {city: build_map(city, folder / city) for city in REAL}


def test_blackstone_objects_come_from_the_record(maps):
    semantic_map = maps["blackstone"]
    record = {i: f for i, f in drawn_facts("blackstone").items() if f.image_kind == "object"}
    assert len(record) == 8
    objects = [lm for lm in semantic_map.landmarks.values() if not lm.name]
    assert {lm.id for lm in objects} == set(record)
    assert all(lm.tags == {} and lm.captions == () for lm in objects)
    index = MapIndex(semantic_map)
    assert index.drawn == {i: {"object": f.object_kind, "colour": f.colour}
                           for i, f in record.items()}
    for landmark_id, facts in record.items():
        phrases = {d.phrase for d in index.describing[index.position[landmark_id]]}
        assert f"{facts.colour} {facts.object_kind.replace('_', ' ')}" in phrases
        assert all(d.modality == "image" for d in index.describing[index.position[landmark_id]])
    cases = generate_cases(semantic_map, "blackstone", 0, index=index)
    image = [e for case in cases for e in case.expressions if e.modality == "image"]
    assert image and all(e.figure_landmark in record for e in image)


def test_auckland_has_storefronts_and_no_image_only_objects(maps):
    semantic_map = maps["auckland"]
    assert drawn_objects(semantic_map) == {}
    stores = {i for i, f in drawn_facts("auckland").items() if f.image_kind == "storefront"}
    assert stores == {lm.id for lm in semantic_map.landmarks.values() if lm.images}
    assert all(lm.name and lm.captions == () for lm in semantic_map.landmarks.values())


def test_tags_and_captions_are_never_taken_for_the_truth(maps):
    """A map without a builder's record has no image references, whatever its text says."""
    semantic_map = maps["blackstone"]
    car = semantic_map.landmarks["red_car"]
    leaky = replace(car, tags={"object": "car", "colour": "red"},
                    captions=(Caption("A red car on the sidewalk.", "rendered"),))
    other = replace(semantic_map, name="my_street",
                    landmarks={**semantic_map.landmarks, "red_car": leaky})
    assert drawn_objects(other) == {}
    assert MapIndex(other).drawn == {}
    # Under its city's name the record decides, and the leaked text changes nothing.
    same_name = replace(other, name="blackstone")
    assert drawn_objects(same_name) == drawn_objects(semantic_map)
    # A map named blackstone that lacks a recorded object is refused with the object named.
    broken = replace(semantic_map, landmarks={
        i: lm for i, lm in semantic_map.landmarks.items() if i != "white_car"})
    with pytest.raises(ValueError, match="'white_car', the map has no such landmark"):
        drawn_objects(broken)
