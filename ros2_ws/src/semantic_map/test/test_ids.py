"""Landmark ids follow DESIGN.md's rule."""

import pytest
from semantic_map.core.ids import assign_landmark_ids, is_landmark_id, landmark_id


@pytest.mark.parametrize(("name", "expected"), [
    ("Pääposti", "paaposti"),
    ("Panera Bread", "panera_bread"),
    ("62 on the Park", "lm_62_on_the_park"),
    ("Dunkin' Donuts", "dunkin_donuts"),
    ("  --Café  Crème--  ", "cafe_creme"),
    ("Emerson College - Little Building", "emerson_college_little_building"),
    ("St. James Church", "st_james_church"),
    ("ÅBO", "abo"),
    ("7-Eleven", "lm_7_eleven"),
    ("Ruk Sushi & Thai", "ruk_sushi_thai"),
    ("東京", "landmark"),
    ("", "landmark"),
])
def test_landmark_id(name: str, expected: str) -> None:
    assert landmark_id(name) == expected
    assert is_landmark_id(landmark_id(name))


def test_assign_numbers_clashes_in_order() -> None:
    names = ["Starbucks", "Café", "starbucks", "STARBUCKS!", "Cafe"]
    assert assign_landmark_ids(names) == [
        "starbucks", "cafe", "starbucks_2", "starbucks_3", "cafe_2"]


def test_assign_skips_taken_suffixes() -> None:
    assert assign_landmark_ids(["a b", "a_b_2", "A B"]) == ["a_b", "a_b_2", "a_b_3"]
    assert assign_landmark_ids(["x"], taken=["x"]) == ["x_2"]


@pytest.mark.parametrize("text", ["", "1abc", "Abc", "a-b", "_a"])
def test_invalid_ids(text: str) -> None:
    assert not is_landmark_id(text)
