"""SRER + lifting (core/srer): the committed span tagger, the relation parser, lifting, errors.

The tagger's accuracy on its held-out commands is the evaluation package's
(``lang2ltl2_eval/test/test_srer_held_out.py``).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from lang2ltl2_grounding.core.errors import (
    InvalidCommandError,
    ModelFileError,
    UnsupportedCommandError,
)
from lang2ltl2_grounding.core.srer import (
    EmbeddedSpatialReferenceRecognizer,
    lift,
    make_recognizer,
    parse_expression,
)
from lang2ltl2_grounding.core.srer.tagger import DEFAULT_MODEL_PATH, SpanTagger
from lang2ltl2_grounding.core.types import SpatialPredicate


@pytest.fixture(scope="module")
def recognizer() -> EmbeddedSpatialReferenceRecognizer:
    return EmbeddedSpatialReferenceRecognizer()


def _pairs(lifted) -> list[tuple]:  # noqa: ANN001
    return [(p.symbol, p.expression, p.relation, p.figure, p.grounds) for p in lifted.predicates]


def test_headline_command(recognizer: EmbeddedSpatialReferenceRecognizer) -> None:
    command = "go to Panera Bread and then the supermarket, and always avoid Happy Lamb Hot Pot"
    lifted = recognizer.recognize(command)
    assert lifted.command == command
    assert lifted.lifted_command == "go to a and then b, and always avoid c"
    assert lifted.predicates == (
        SpatialPredicate("a", "Panera Bread", "", "Panera Bread", ()),
        SpatialPredicate("b", "the supermarket", "", "the supermarket", ()),
        SpatialPredicate("c", "Happy Lamb Hot Pot", "", "Happy Lamb Hot Pot", ()),
    )


@pytest.mark.parametrize(
    ("command", "lifted_command", "predicates"),
    [
        ("visit the red car to the right of the bakery", "visit a",
         [("a", "the red car to the right of the bakery", "right of", "red car", ("bakery",))]),
        ("go to the bench between the cafe and the bank", "go to a",
         [("a", "the bench between the cafe and the bank", "between", "bench",
           ("cafe", "bank"))]),
        ("go to the bank at most twice", "go to a at most twice",
         [("a", "the bank", "", "the bank", ())]),
        ("visit the bank, then Seybolt Park, and never go to the bank before Seybolt Park",
         "visit a, then b, and never go to a before b",
         [("a", "the bank", "", "the bank", ()), ("b", "Seybolt Park", "", "Seybolt Park", ())]),
        ("go to the tree on the left side of the church and avoid the blue car near the bank",
         "go to a and avoid b",
         [("a", "the tree on the left side of the church", "left of", "tree", ("church",)),
          ("b", "the blue car near the bank", "near", "blue car", ("bank",))]),
    ],
)
def test_commands(recognizer: EmbeddedSpatialReferenceRecognizer, command: str,
                  lifted_command: str, predicates: list[tuple]) -> None:
    lifted = recognizer.recognize(command)
    assert lifted.lifted_command == lifted_command
    assert _pairs(lifted) == predicates


def test_lower_case_names(recognizer: EmbeddedSpatialReferenceRecognizer) -> None:
    lifted = recognizer.recognize("go to panera bread and then the supermarket")
    assert lifted.lifted_command == "go to a and then b"
    assert [p.expression for p in lifted.predicates] == ["panera bread", "the supermarket"]


def test_held_out_metrics_file_matches_the_model() -> None:
    metrics = json.loads(DEFAULT_MODEL_PATH.with_name("metrics.json").read_text())
    checksum = DEFAULT_MODEL_PATH.with_name("tagger.pt.sha256").read_text().split()[0]
    assert metrics["sha256"] == checksum
    assert DEFAULT_MODEL_PATH.stat().st_size < 10 * 1024 * 1024


@pytest.mark.parametrize(
    ("command", "error", "words"),
    [
        ("", InvalidCommandError, "the command is empty"),
        ("   \n ", InvalidCommandError, "the command is empty"),
        ("go to the bank " * 200, InvalidCommandError, "limit of 2000"),
        ("go to the bank\0 and then the park", InvalidCommandError,
         r"NUL character \(\\0\) at position 14"),
    ],
)
def test_invalid_commands(recognizer: EmbeddedSpatialReferenceRecognizer, command: str,
                          error: type, words: str) -> None:
    with pytest.raises(error, match=words):
        recognizer.recognize(command)


def test_more_than_five_expressions_is_unsupported(
        recognizer: EmbeddedSpatialReferenceRecognizer) -> None:
    command = ("visit the bank, the park, the church, the cafe, the school and the library")
    with pytest.raises(UnsupportedCommandError, match="symbol set has 5"):
        recognizer.recognize(command)


def test_no_expression_is_unsupported() -> None:
    with pytest.raises(UnsupportedCommandError, match="found no landmark"):
        lift("keep going", [])


def test_symbol_words_outside_expressions_are_replaced() -> None:
    command = "take a left, then go to the bank; plan A is to visit the park"
    lifted = lift(command, [(command.index("the bank"), command.index("the bank") + 8),
                            (command.index("the park"), len(command))])
    assert lifted.lifted_command == "take an left, then go to a; plan an is to visit b"


def test_the_letters_of_contractions_stay() -> None:
    command = "I'd like you to go to the bank, y'all"
    start = command.index("the bank")
    lifted = lift(command, [(start, start + 8)])
    assert lifted.lifted_command == "I'd like you to go to a, y'all"


def _spans(command: str, *phrases: str) -> list[tuple[int, int]]:
    spans, cursor = [], 0
    for phrase in phrases:
        start = command.index(phrase, cursor)
        spans.append((start, start + len(phrase)))
        cursor = start + len(phrase)
    return spans


def test_a_repeated_mention_of_a_figure_is_that_place() -> None:
    command = ("go to the kiosk east of the bank, then the park, and whenever you are at that "
               "kiosk, come back to the kiosk")
    lifted = lift(command, _spans(command, "the kiosk east of the bank", "the park",
                                  "that kiosk", "the kiosk"))
    assert lifted.lifted_command == (
        "go to a, then b, and whenever you are at a, come back to a")
    assert _pairs(lifted) == [("a", "the kiosk east of the bank", "east of", "kiosk", ("bank",)),
                              ("b", "the park", "", "the park", ())]


def test_a_mention_two_figures_share_is_a_place_of_its_own() -> None:
    command = "visit the kiosk east of the bank and the kiosk west of the park, then the kiosk"
    lifted = lift(command, _spans(command, "the kiosk east of the bank",
                                  "the kiosk west of the park", "the kiosk"))
    assert lifted.lifted_command == "visit a and b, then c"
    # A bare mention before any description is a place of its own too.
    command = "pass the kiosk, then the kiosk east of the bank"
    lifted = lift(command, _spans(command, "the kiosk", "the kiosk east of the bank"))
    assert lifted.lifted_command == "pass a, then b"


def test_relation_without_figure_is_a_place() -> None:
    command = "go to the left of the bank"
    lifted = lift(command, [(6, len(command))])
    assert lifted.lifted_command == "go to a"
    assert _pairs(lifted) == [("a", "the left of the bank", "left of", "", ("bank",))]


@pytest.mark.parametrize(
    ("expression", "relation", "figure", "grounds"),
    [
        ("the red car to the right of the bakery", "right of", "red car", ("bakery",)),
        ("the cafe across from the bank", "opposite to", "cafe", ("bank",)),
        ("the bench beside the fountain", "next to", "bench", ("fountain",)),
        ("the tree on the right-hand side of Seybolt Park", "right of", "tree",
         ("Seybolt Park",)),
        ("the car north-east of the church", "northeast of", "car", ("church",)),
        ("the shop to the south west of the park", "southwest of", "shop", ("park",)),
        ("the bench in between the cafe and the bank", "between", "bench", ("cafe", "bank")),
        ("the van in front of Jiaho supermarket", "in front of", "van",
         ("Jiaho supermarket",)),
        ("the dog behind the car", "behind", "dog", ("car",)),
        ("the car on the far flank of the bank", "on the far flank of", "car", ("bank",)),
        ("the Museum at the University of Denver", "", "the Museum at the University of Denver",
         ()),
        ("Bank of America", "", "Bank of America", ()),
        ("Near East Bakery", "", "Near East Bakery", ()),
        ("the supermarket", "", "the supermarket", ()),
    ],
)
def test_relation_parser(expression: str, relation: str, figure: str,
                         grounds: tuple[str, ...]) -> None:
    parsed = parse_expression(expression)
    assert (parsed.relation, parsed.figure, parsed.grounds) == (relation, figure, grounds)


def test_corrupt_model_is_refused(tmp_path: Path) -> None:
    model = tmp_path / "tagger.pt"
    model.write_bytes(DEFAULT_MODEL_PATH.read_bytes()[:-10] + b"0123456789")
    (tmp_path / "tagger.pt.sha256").write_text(
        DEFAULT_MODEL_PATH.with_name("tagger.pt.sha256").read_text())
    with pytest.raises(ModelFileError, match="does not match its checksum"):
        SpanTagger.load(model)
    with pytest.raises(ModelFileError, match="missing"):
        SpanTagger.load(tmp_path / "absent.pt")


def test_unknown_backend() -> None:
    with pytest.raises(ValueError, match="'embedded' or 'remote'"):
        make_recognizer("magic")


@pytest.mark.parametrize(
    "module",
    ["lang2ltl2_grounding.core.srer", "lang2ltl2_grounding.core.reg",
     "lang2ltl2_grounding.core.spg", "lang2ltl2_grounding.core.relations",
     "lang2ltl2_grounding.core.embeddings"],
)
def test_cores_do_not_import_rclpy(module: str) -> None:
    code = (f"import sys, {module}; "
            "bad = [m for m in sys.modules if m == 'rclpy' or m.endswith('_msgs')]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


def test_a_verb_opening_the_command_is_not_a_place(
        recognizer: EmbeddedSpatialReferenceRecognizer) -> None:
    lifted = recognizer.recognize(
        "loop red pelican music, the sports shop and westwoods village square. forever.")
    assert lifted.lifted_command == "loop a, b and c. forever."
    # A name that opens the command stays a place (the map's names, or not a verb).
    recognizer.use_landmark_names(["Loop"])
    try:
        assert len(recognizer.recognize("Loop Starbucks and the bank").predicates) == 3
    finally:
        recognizer.use_landmark_names([])


@pytest.mark.parametrize(("command", "lifted", "figures"), [
    # texting shorthand is read spelled out ("n" and, "til" until, "2" to before an article)
    ("pls patrol the yellow bicycle n the bus stop, just keep going back n forth til i say stop",
     "pls patrol a n b, just keep going back n forth til i say stop",
     ["the yellow bicycle", "the bus stop"]),
    ("go 2 the car next to the red bicycle then the bus stop west of the bank thx",
     "go 2 a then b thx", ["car", "bus stop"]),
    # a day is no place; the speaker ("I ... of it") is no place
    ("Tonight I need you to watch the bank and the cafe", "Tonight I need you to watch a and b",
     ["the bank", "the cafe"]),
    ("go to the cafe across from the bank, I mean on the far side of it, then the park",
     "go to a, I mean on the far side of it, then b", ["cafe", "the park"]),
    # "<description> called <name>" is the name
    ("go to the sushi place called Ruk Sushi, then the bus stop", "go to a, then b",
     ["Ruk Sushi", "the bus stop"]),
    ("there's a pizza place named Domino's, go there", "there's a, go there", ["Domino's"]),
    # "stop" after "bus" or "tram" is the noun, never the verb of "stop by"
    ("Bus stop first. Then the bike to the left of the bank. Then the car.",
     "a first. Then b. Then c.", ["Bus stop", "bike", "the car"]),
    # words that name nothing by themselves are no place ("at some point", "bring us back")
    ("stop at the bank, and at some point also get food from the cafe",
     "stop at a, and at some point also get food from b", ["the bank", "the cafe"]),
])
def test_words_of_people_and_times_are_no_places(
        recognizer: EmbeddedSpatialReferenceRecognizer, command: str, lifted: str,
        figures: list[str]) -> None:
    result = recognizer.recognize(command)
    assert result.lifted_command == lifted
    assert [p.figure for p in result.predicates] == figures


def test_a_pronoun_ground_keeps_its_relation(
        recognizer: EmbeddedSpatialReferenceRecognizer) -> None:
    # "near it" is read as a relation, for REG to refuse "it" with a reason, never dropped.
    (_, bank) = recognizer.recognize("go to the cafe and then the bank near it").predicates
    assert (bank.figure, bank.relation, bank.grounds) == ("bank", "near", ("it",))
