"""The map's landmark names as the SRER tagger's gazetteer (core/srer/gazetteer.py).

Matching and links with hand-made names; the constrained Viterbi pass with hand-made scores;
then the committed tagger on commands whose proper names it cuts without the gazetteer.
"""

from __future__ import annotations

import numpy as np
import pytest
from lang2ltl2_grounding.core.srer import EmbeddedSpatialReferenceRecognizer
from lang2ltl2_grounding.core.srer.gazetteer import (
    AFTER_NAME,
    BREAK,
    CONTINUE,
    FREE,
    IN_NAME,
    NAMED,
    RELATING,
    SEPARATE,
    NameGazetteer,
)
from lang2ltl2_grounding.core.srer.roles import ROLE_TAGS, decode_tags
from lang2ltl2_grounding.core.srer.text import tokenize


def _words(text: str) -> list[str]:
    return [token.text for token in tokenize(text)]


def test_names_match_leftmost_longest_and_case_insensitively() -> None:
    gazetteer = NameGazetteer(["Food Market", "Food Market Herkku", "Lamy oy", "Kulma", "", "--"])
    assert gazetteer.size == 4  # the empty and the punctuation-only names are skipped
    words = _words("the bus stop south of the food market herkku Kulma Lamy Oy")
    assert gazetteer.matches(words) == [(6, 9), (9, 10), (10, 12)]
    links = gazetteer.links(words)
    assert list(links[6:12]) == [FREE, CONTINUE, CONTINUE, BREAK, BREAK, CONTINUE]
    assert not links[:6].any()


def test_a_list_of_names_and_an_article_after_a_name_break_the_run() -> None:
    gazetteer = NameGazetteer(["Deliberi", "Pop Pankki", "Wildflour", "Cahn's wine and spirits"])
    words = _words("the shop by Deliberi and Pop Pankki")
    assert list(gazetteer.links(words)[3:]) == [FREE, SEPARATE, BREAK, CONTINUE]
    words = _words("the shop between Deliberi and Pop Pankki")  # two grounds: joined
    assert list(gazetteer.links(words)[3:]) == [FREE, BREAK, BREAK, CONTINUE]
    words = _words("the car near Wildflour the Indian restaurant")
    assert list(gazetteer.links(words)[3:6]) == [FREE, BREAK, FREE]
    words = _words("visit Wildflour alongside the bank")  # a relation word after a name
    assert list(gazetteer.links(words)) == [FREE, FREE, AFTER_NAME, FREE, FREE]
    words = _words("visit Wildflour by the Deliberi")  # between two names: a relation
    assert list(gazetteer.links(words)) == [FREE, FREE, RELATING, FREE, FREE]
    words = _words("visit Wildflour before Deliberi")  # a temporal word is not
    assert not gazetteer.links(words).any()
    words = _words("visit the Wildflour cafe")  # a kind word may follow: not constrained
    assert not gazetteer.links(words).any()
    # the "and" of a name is inside it
    words = _words("visit Cahn's wine and spirits")
    assert set(gazetteer.links(words)[2:]) == {CONTINUE}


def test_a_command_with_no_name_has_no_links() -> None:
    assert not NameGazetteer(["Panera Bread"]).links(_words("go to the red car")).any()


def test_name_roles() -> None:
    gazetteer = NameGazetteer(["Kulma", "Lamy oy", "wild", "Near", "Panera"])
    words = _words("Panera then the store right of Kulma Lamy oy near wild Near")
    assert list(gazetteer.name_roles(words)) == [
        IN_NAME,  # capitalized, but the command's first word
        FREE, FREE, FREE, FREE, FREE,
        NAMED,  # capitalized, inside the command
        NAMED, NAMED,  # more than one word
        FREE,  # "near" is a relation word: the name "Near" is exempt
        IN_NAME,  # lower case
        FREE]


def test_name_roles_bar_relation_and_outside_tags() -> None:
    scores = _scores(["B-F", "I-R", "I-R", "I-G"])  # "store right of Kulma"
    scores[3] = _scores(["O"])[0]  # ... with "Kulma" read as outside
    names = np.array([FREE, FREE, FREE, NAMED])
    assert [ROLE_TAGS[t] for t in decode_tags(scores, None, names)] == [
        "B-F", "I-R", "I-R", "I-G"]
    scores[2] = _scores(["I-G"])[0]  # "right" alone as the relation, "of Kulma" the ground
    scores[3] = _scores(["I-R"])[0]  # ... and "Kulma" a relation word
    names = np.array([FREE, FREE, FREE, IN_NAME])
    assert ROLE_TAGS[decode_tags(scores, None, names)[3]] not in ("I-R", "I-X")


def _scores(preferred: list[str]) -> np.ndarray:
    """Log-probabilities that prefer the given tag at each position (others far behind)."""
    scores = np.full((len(preferred), len(ROLE_TAGS)), -5.0)
    for position, tag in enumerate(preferred):
        scores[position, ROLE_TAGS.index(tag)] = -0.1
    return scores


def test_continue_keeps_a_name_in_one_role_run() -> None:
    # "Cafe by the Sea": the scores read "by the Sea" as a relation and its ground.
    scores = _scores(["B-F", "I-R", "I-G", "I-G"])
    assert [ROLE_TAGS[t] for t in decode_tags(scores)] == ["B-F", "I-R", "I-G", "I-G"]
    links = np.array([FREE, CONTINUE, CONTINUE, CONTINUE])
    assert [ROLE_TAGS[t] for t in decode_tags(scores, links)] == ["B-F", "I-F", "I-F", "I-F"]


def test_break_ends_a_figure_where_the_next_name_begins() -> None:
    scores = _scores(["B-F", "I-F"])  # "Kirjatalo Bystro" read as one figure
    scores[1, ROLE_TAGS.index("B-F")] = -1.0  # a new figure is the runner-up
    links = np.array([FREE, BREAK])
    assert [ROLE_TAGS[t] for t in decode_tags(scores, links)] == ["B-F", "B-F"]


def test_all_outside_stays_allowed() -> None:
    scores = _scores(["O", "O", "O"])
    links = np.array([FREE, CONTINUE, BREAK])
    assert [ROLE_TAGS[t] for t in decode_tags(scores, links)] == ["O", "O", "O"]


@pytest.fixture(scope="module")
def recognizer() -> EmbeddedSpatialReferenceRecognizer:
    return EmbeddedSpatialReferenceRecognizer()


NAMES = ["Ateneumin julkisivuveistokset", "Maalaistentalon julkisivuveistokset",
         "Scandinavian Logistic Path OY", "Tre", "Somsola", "CAG"]


@pytest.mark.parametrize(("command", "expressions"), [
    ("go to the hotel north of the Somsola and Ateneumin julkisivuveistokset",
     ["the hotel north of the Somsola", "Ateneumin julkisivuveistokset"]),
    ("visit the CAG on the left side of Scandinavian Logistic Path OY, then "
     "Maalaistentalon julkisivuveistokset",
     ["the CAG on the left side of Scandinavian Logistic Path OY",
      "Maalaistentalon julkisivuveistokset"]),
])
def test_the_map_names_keep_the_tagger_from_cutting_them(
        recognizer: EmbeddedSpatialReferenceRecognizer, command: str,
        expressions: list[str]) -> None:
    recognizer.use_landmark_names(NAMES)
    try:
        spans = recognizer.find_expressions(command)
        assert [command[start:end] for start, end in spans] == expressions
    finally:
        recognizer.use_landmark_names([])


def test_without_the_names_the_tagger_cuts_one(
        recognizer: EmbeddedSpatialReferenceRecognizer) -> None:
    command = "go to the hotel north of the Somsola and Ateneumin julkisivuveistokset"
    spans = recognizer.find_expressions(command)  # what the gazetteer fixes
    assert [command[start:end] for start, end in spans] != [
        "the hotel north of the Somsola", "Ateneumin julkisivuveistokset"]


@pytest.mark.parametrize(("command", "names", "expressions"), [
    ("go to the furniture shop by Deliberi and Pop Pankki", ["Deliberi", "Pop Pankki"],
     ["the furniture shop by Deliberi", "Pop Pankki"]),
    ("you can visit Wood by North Branch Arts but only one time at most",
     ["Wood", "North Branch Arts"], ["Wood by North Branch Arts"]),
    ("eventually reach the white car not far from Wildflour the Indian restaurant",
     ["Wildflour"], ["the white car not far from Wildflour", "the Indian restaurant"]),
])
def test_two_names_in_a_list_are_two_places(
        recognizer: EmbeddedSpatialReferenceRecognizer, command: str, names: list[str],
        expressions: list[str]) -> None:
    recognizer.use_landmark_names(names)
    try:
        spans = recognizer.find_expressions(command)
    finally:
        recognizer.use_landmark_names([])
    assert [command[start:end] for start, end in spans] == expressions


def test_an_and_inside_a_name_does_not_split_between(
        recognizer: EmbeddedSpatialReferenceRecognizer) -> None:
    recognizer.use_landmark_names(["Friends & Brgrs", "Kinopalatsi"])
    try:
        (predicate,) = recognizer.recognize(
            "go to the cafe between Friends & Brgrs and Kinopalatsi").predicates
    finally:
        recognizer.use_landmark_names([])
    assert predicate.relation == "between"
    assert list(predicate.grounds) == ["Friends & Brgrs", "Kinopalatsi"]


def test_a_relation_the_tagger_left_in_a_figure_is_read_outside_names(
        recognizer: EmbeddedSpatialReferenceRecognizer) -> None:
    # The shipped tagger reads "the bank behind Kiila" here as one figure (without the names
    # too); with the map's names, the words between the figure and the name are its relation.
    command = ("Avoid the kiosk in front of Helsingin Pantti until you have been to the bank "
               "behind Kiila.")
    recognizer.use_landmark_names(["Helsingin Pantti", "Kiila", "Cafe by the Sea"])
    try:
        last = recognizer.recognize(command).predicates[-1]
        name = recognizer.recognize("go to the cafe by the sea, then the bank").predicates[0]
    finally:
        recognizer.use_landmark_names([])
    assert (last.figure, last.relation, last.grounds) == ("bank", "behind", ("Kiila",))
    assert (name.figure, name.relation) == ("the cafe by the sea", "")  # a name stays whole
    assert not recognizer.recognize(command).predicates[-1].relation  # the tagger alone
