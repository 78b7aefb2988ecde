"""The SRER role tagger's pieces and the recognizer on the phenomena of issue 23, item 1.

Role decoding and relation reading (core/srer/roles.py, relation_matcher.py) with hand-made
inputs; then the committed model through the whole embedded recognizer. Its accuracy on the
hand-written dev set is ``lang2ltl2_eval/test/test_srer_dev.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
from lang2ltl2_grounding.core.errors import UnsupportedCommandError
from lang2ltl2_grounding.core.relations import satisfies
from lang2ltl2_grounding.core.srer import EmbeddedSpatialReferenceRecognizer
from lang2ltl2_grounding.core.srer.relation_matcher import RelationMatcher
from lang2ltl2_grounding.core.srer.roles import (
    ALLOWED,
    ROLE_TAGS,
    canonical_relation,
    decode_tags,
    expressions_from_tags,
)


def test_expressions_from_tags() -> None:
    tags = ["O", "O", "B-F", "I-F", "I-X", "I-X", "I-R", "I-G", "I-G", "I-X", "I-G",
            "O", "B-R", "I-R", "I-R", "I-G", "B-F"]
    found = expressions_from_tags(tags)
    assert [e.span for e in found] == [(2, 11), (12, 16), (16, 17)]
    assert found[0].figure == (2, 4) and found[0].relation == (6,)
    assert found[0].grounds == ((7, 9), (10, 11))
    assert found[1].figure is None and found[1].grounds == ((15, 16),)
    assert found[2].figure == (16, 17) and not found[2].relation


def test_a_relation_without_ground_names_its_landmark_directly() -> None:
    (found,) = expressions_from_tags(["B-F", "I-R", "I-X"])
    assert found.relation == () and found.figure == (0, 3)


def test_a_temporal_connective_is_never_a_relation_word() -> None:
    tokens = ["visit", "X", "before", "Y"]
    scores = np.full((4, len(ROLE_TAGS)), -5.0)
    for position, tag in enumerate(["O", "B-F", "I-R", "I-G"]):  # the tagger's preference
        scores[position, ROLE_TAGS.index(tag)] = -0.1
    assert [ROLE_TAGS[t] for t in decode_tags(scores)] == ["O", "B-F", "I-R", "I-G"]
    tags = [ROLE_TAGS[t] for t in decode_tags(scores, tokens=tokens)]
    assert tags[2] not in ("B-R", "I-R")
    assert [ROLE_TAGS[t] for t in decode_tags(scores, tokens=["visit", "X", "beside", "Y"])
            ] == ["O", "B-F", "I-R", "I-G"]  # other words are left as the tagger reads them


def test_a_figure_or_ground_never_ends_on_an_article_or_conjunction() -> None:
    tokens = ["shop", "by", "Pentik", "and", "point"]
    scores = np.full((5, len(ROLE_TAGS)), -5.0)
    for position, tag in enumerate(["B-F", "I-R", "I-G", "I-G", "B-F"]):  # "Pentik and" | point
        scores[position, ROLE_TAGS.index(tag)] = -0.1
    assert [ROLE_TAGS[t] for t in decode_tags(scores)][3] == "I-G"
    assert [ROLE_TAGS[t] for t in decode_tags(scores, tokens=tokens)] == [
        "B-F", "I-R", "I-G", "O", "B-F"]
    ends = np.full((2, len(ROLE_TAGS)), -5.0)  # "... the" at the end of the command
    ends[0, ROLE_TAGS.index("B-F")] = ends[1, ROLE_TAGS.index("I-F")] = -0.1
    assert [ROLE_TAGS[t] for t in decode_tags(ends, tokens=["cafe", "the"])][1] == "O"


def test_to_the_side_of_after_a_place_is_its_relation() -> None:
    tokens = ["visit", "lobby", "to", "the", "northwest", "of", "Unity"]
    scores = np.full((7, len(ROLE_TAGS)), -5.0)
    # the tagger's preference: "lobby" | "to" outside | "the northwest of Unity" figure-less
    for position, tag in enumerate(["O", "B-F", "O", "B-R", "I-R", "I-R", "I-G"]):
        scores[position, ROLE_TAGS.index(tag)] = -0.1
    scores[2, ROLE_TAGS.index("I-R")] = scores[3, ROLE_TAGS.index("I-R")] = -1.0
    assert [ROLE_TAGS[t] for t in decode_tags(scores)][2:4] == ["O", "B-R"]
    assert [ROLE_TAGS[t] for t in decode_tags(scores, tokens=tokens)] == [
        "O", "B-F", "I-R", "I-R", "I-R", "I-R", "I-G"]
    after_a_verb = ["go", "to", "the", "east", "of", "Unity"]  # a figure-less place: as read
    verb_scores = np.full((6, len(ROLE_TAGS)), -5.0)
    for position, tag in enumerate(["O", "O", "B-R", "I-R", "I-R", "I-G"]):
        verb_scores[position, ROLE_TAGS.index(tag)] = -0.1
    assert [ROLE_TAGS[t] for t in decode_tags(verb_scores, tokens=after_a_verb)] == [
        "O", "O", "B-R", "I-R", "I-R", "I-G"]


@pytest.mark.parametrize("command", [
    "go to Medex Beauty Clinic, but do not visit Saksalaisten sotilaiden hauta before Medex "
    "Beauty Clinic",
    "visit Kappeli Ravintola after Fazer Cafe Kluuvikatu and then go home to Teurastamo",
])
def test_recognizer_reads_before_and_after_as_time(command: str) -> None:
    lifted = EmbeddedSpatialReferenceRecognizer().recognize(command)
    assert all(not predicate.relation for predicate in lifted.predicates), lifted.predicates


def test_decoding_keeps_to_allowed_transitions() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        scores = np.log(rng.dirichlet(np.ones(len(ROLE_TAGS)), size=12))
        tags = decode_tags(scores)
        assert ROLE_TAGS[tags[0]] in ("O", "B-F", "B-R")
        assert ROLE_TAGS[tags[-1]] in ("O", "B-F", "I-F", "I-G")
        assert all(ALLOWED[a, b] for a, b in zip(tags, tags[1:], strict=False))


@pytest.mark.parametrize(
    ("phrase", "relation"),
    [("to the left of", "left of"), ("slightly west of", "west of"),
     ("a bit to the right of", "right of"), ("just north-east of", "northeast of"),
     ("the east of", "east of"), ("the front of", "in front of"),
     ("the western side of", "west of"), ("at", "at"), ("right at", "at"),
     ("immediately behind", "behind"), ("on the near side of", "in front of"),
     ("beyond", "behind"), ("up the road from", None)],
)
def test_canonical_relation(phrase: str, relation: str | None) -> None:
    from lang2ltl2_grounding.core.srer.lexicon import READ_RELATION_PHRASES

    assert canonical_relation(phrase, READ_RELATION_PHRASES) == relation


class _WordEmbedder:
    """Bag-of-words vectors over a small vocabulary: similar phrases share words."""

    def __init__(self) -> None:
        self.vocabulary: dict[str, int] = {}

    def embed(self, texts):  # noqa: ANN001, ANN201
        rows = []
        for text in texts:
            row = np.zeros(512, dtype=np.float32)
            for word in text.replace("-", " ").split():
                row[self.vocabulary.setdefault(word, len(self.vocabulary) % 512)] += 1.0
            rows.append(row / max(np.linalg.norm(row), 1e-9))
        return np.stack(rows)


def test_unlisted_relation_goes_to_the_nearest_or_is_refused_by_name() -> None:
    matcher = RelationMatcher(_WordEmbedder(), min_similarity=0.6)
    assert matcher.match("on the eastern flank of", 1) == "east of"
    with pytest.raises(UnsupportedCommandError, match="'kitty-corner from'.*not one the robot"):
        matcher.match("kitty-corner from", 1, "the cafe kitty-corner from Citibank")
    with pytest.raises(UnsupportedCommandError, match="'miles away from' .*not supported"):
        matcher.match("miles away from", 1)
    with pytest.raises(UnsupportedCommandError, match="'far from' .*not supported"):
        matcher.match("far from", 1)
    with pytest.raises(UnsupportedCommandError, match="two reference landmarks"):
        matcher.match("between", 1)


def test_at_is_a_smaller_near() -> None:
    assert satisfies("at", (10.0, 0.0), [(0.0, 0.0)], (0.0, -5.0))
    assert satisfies("at", (0.0, 0.0), [(0.0, 0.0)], (0.0, -5.0))
    assert not satisfies("at", (30.0, 0.0), [(0.0, 0.0)], (0.0, -5.0))
    assert satisfies("near", (30.0, 0.0), [(0.0, 0.0)], (0.0, -5.0))


@pytest.fixture(scope="module")
def recognizer() -> EmbeddedSpatialReferenceRecognizer:
    return EmbeddedSpatialReferenceRecognizer()


def _parts(recognizer: EmbeddedSpatialReferenceRecognizer, command: str) -> list[tuple]:
    lifted = recognizer.recognize(command)
    return [(p.relation, p.figure, p.grounds) for p in lifted.predicates]


@pytest.mark.parametrize(
    ("command", "parts"),
    [
        ("go to the van that is behind the school", [("behind", "van", ("school",))]),
        ("go to the scooter standing next to the gym", [("next to", "scooter", ("gym",))]),
        ("go to the bench slightly west of the library", [("west of", "bench", ("library",))]),
        ("go to the red car between the cafe and the bank",
         [("between", "red car", ("cafe", "bank"))]),
        ("go to Cafe by the Sea, then the bank", [("", "Cafe by the Sea", ()),
                                                  ("", "the bank", ())]),
        ("go to the bakery next to Cafe by the Sea",
         [("next to", "bakery", ("Cafe by the Sea",))]),
        ("go to the car at the bank", [("at", "car", ("bank",))]),
        ("go to the east of the station", [("east of", "", ("station",))]),
        ("go to the bank, the park, the church, the cafe and the school",
         [("", "the bank", ()), ("", "the park", ()), ("", "the church", ()),
          ("", "the cafe", ()), ("", "the school", ())]),
    ],
)
def test_recognizer_phenomena(recognizer: EmbeddedSpatialReferenceRecognizer, command: str,
                              parts: list[tuple]) -> None:
    assert _parts(recognizer, command) == parts


@pytest.mark.parametrize("phrase", ["frobnicated to", "diagonally under", "two doors past",
                                    "wibbled across from"])
def test_words_between_a_figure_and_a_place_are_never_dropped(
        recognizer: EmbeddedSpatialReferenceRecognizer, phrase: str) -> None:
    """An unknown relation is mapped or refused with its words named, never left out."""
    recognizer.use_landmark_names(["Panera Bread", "Citibank"])
    try:
        lifted = recognizer.recognize(f"go to the cafe {phrase} Panera Bread, then visit Citibank")
    except UnsupportedCommandError as error:
        assert phrase.split()[-1] in str(error) and "not" in str(error)
    else:
        first = lifted.predicates[0]
        assert first.relation and first.grounds == ("Panera Bread",), lifted
    finally:
        recognizer.use_landmark_names([])


def test_recognizer_refuses_an_unsupported_relation(
        recognizer: EmbeddedSpatialReferenceRecognizer) -> None:
    with pytest.raises(UnsupportedCommandError, match="away from' .*not supported"):
        recognizer.recognize("go to the cafe miles away from the bank")
    with pytest.raises(UnsupportedCommandError, match="'on( top of)?' .*not supported"):
        recognizer.recognize("go to the box on top of the fridge")
