"""Acceptance (core/acceptance.py): no task from nonsense, each part checked, the weakest named."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Sequence

import pytest
from lang2ltl2_grounding.core.acceptance import (
    DEFAULT_MIN_GROUNDING_SIMILARITY,
    AcceptancePolicy,
    Part,
    command_verbs,
    names_with_symbols,
    stray_characters,
    weakest,
)
from lang2ltl2_grounding.core.errors import CommandRefusedError, GroundingError
from lang2ltl2_grounding.core.pipeline import GroundingPipeline
from lang2ltl2_grounding.core.types import (
    Candidate,
    LiftedCommand,
    SpatialPredicate,
    SymbolGrounding,
    Translation,
)

POLICY = AcceptancePolicy(min_translation_confidence=0.8, min_grounding_similarity=0.5)


def _lifted(command: str, lifted: str, *expressions: str) -> LiftedCommand:
    predicates = tuple(SpatialPredicate(symbol, text, figure=text)
                       for symbol, text in zip("abcdh", expressions, strict=False))
    return LiftedCommand(command, lifted, predicates)


@pytest.mark.parametrize("lifted", [
    "go to a, then b", "a must be avoided", "keep visiting a forever", "never let a hold",
    "restock d, then h", "visit a at most twice", "always avoid c and reach b",
])
def test_commands_with_a_verb_read_as_tasks(lifted: str) -> None:
    assert command_verbs(lifted)


@pytest.mark.parametrize("lifted", [
    "[ most a",                        # the '[ most supermarket'
    "once always then a twice",        # the word soup
    "always then a", "a", "a b", "a near b north",  # relation words are no verbs
    "a while b", "a b red_bicycle every",  # a function-word homograph; an identifier
    "command: a", "- task: a each eventually",  # keys of data
])
def test_word_soup_has_no_verb(lifted: str) -> None:
    assert command_verbs(lifted) == []
    with pytest.raises(CommandRefusedError,
                       match="does not say what to do|no part of a sentence") as refusal:
        POLICY.check_lifted(_lifted(lifted, lifted))
    assert refusal.value.weakest_part == "task"


def test_the_verb_check_can_be_turned_off() -> None:
    AcceptancePolicy(require_verb=False).check_lifted(_lifted("a", "a"))


@pytest.mark.parametrize(("text", "stray"), [
    ("Pääposti", []), ("McDonald's", []), ("Ben & Jerry's", []), ("St. Paul (north gate)", []),
    ("7-Eleven", []), ("Café Nero", []), ("Bread : left \\ market \"}", [":", "\\", '"', "}"]),
    ("the \x00cafe", ["\x00"]), ("the cafe \U0001F600", ["\U0001F600"]), ("a <b>", ["<", ">"]),
    ("Headlines!", []), ("Stop@Station", []), ("red_bicycle", []), ("x: {y}", [":", "{", "}"]),
])
def test_stray_characters(text: str, stray: list[str]) -> None:
    assert stray_characters(text) == stray


def test_a_phrase_of_stray_symbols_is_refused_naming_it() -> None:
    # the issue's '{command: \n then Bread : left north c at \\ supermarket "}'
    command = '{command: then Bread : left north c at \\ supermarket "}'
    expression = 'Bread : left north c at \\ supermarket "}'
    with pytest.raises(CommandRefusedError, match="stray symbols") as refusal:
        POLICY.check_lifted(_lifted(command, "{command: then a", expression))
    assert refusal.value.weakest_part == f"referring expression {expression!r}"
    AcceptancePolicy(require_word_phrases=False, require_verb=False).check_lifted(
        _lifted(command, "{command: then a", expression))


def test_symbols_of_a_landmark_name_are_not_stray() -> None:
    names = names_with_symbols(['Emporio "U"', "T`UOMO Menswear", "Le Chef", "Pääposti"])
    assert names == ('Emporio "U"', "T`UOMO Menswear")
    command = 'go to the pub alongside emporio "u", then T`UOMO Menswear'
    lifted = _lifted(command, "go to a, then b", 'the pub alongside emporio "u"',
                     "T`UOMO Menswear")
    with pytest.raises(CommandRefusedError, match="stray symbols"):
        POLICY.check_lifted(lifted)  # without the map's names
    POLICY.check_lifted(lifted, names)
    with pytest.raises(CommandRefusedError, match="stray symbols"):  # other symbols still are
        POLICY.check_lifted(_lifted('go to Emporio "U" {x}', "go to a", 'Emporio "U" {x}'),
                            names)


def test_a_phrase_that_is_not_in_the_command_is_refused() -> None:
    with pytest.raises(CommandRefusedError, match="not a phrase of the command"):
        POLICY.check_lifted(_lifted("go to the bakery", "go to a", "the bank"))
    # case and spacing do not matter
    POLICY.check_lifted(_lifted("go to  The Bakery", "go to a", "the bakery"))


def test_a_phrase_without_words_is_refused() -> None:
    with pytest.raises(CommandRefusedError, match="no word"):
        POLICY.check_lifted(_lifted("go to 42", "go to a", "42"))


def test_control_and_other_symbols_in_the_lifted_command_are_refused() -> None:
    with pytest.raises(CommandRefusedError, match="no part of a sentence"):
        POLICY.check_lifted(_lifted("go to \x07a", "go to \x07a"))
    for data in ("{command: go to a}", "go to a \\ b", "go to a | b", "go to a = b"):
        with pytest.raises(CommandRefusedError, match="no part of a sentence"):
            POLICY.check_lifted(_lifted(data, data))
    for arrows in ("go to a -> b", "go to a => b -> c", "go to a \u2192 b", "go to a + b"):
        POLICY.check_lifted(_lifted(arrows, arrows))  # arrows read as "then"
    POLICY.check_lifted(_lifted("remember: go to a", "remember: go to a"))


def test_translation_confidence_threshold() -> None:
    lifted = _lifted("go to the bakery", "go to a", "the bakery")
    assert POLICY.check_translation(lifted, Translation("F a", 0.8)) == Part("translation", 0.8)
    with pytest.raises(CommandRefusedError, match=r"0\.79 < 0\.80") as refusal:
        POLICY.check_translation(lifted, Translation("F a", 0.79))
    assert refusal.value.weakest_part == "translation"
    assert refusal.value.confidence == pytest.approx(0.79)


def test_phrase_similarity_floor() -> None:
    ranked = [[Candidate("bakery", 0.7)], [Candidate("bank", 0.49), Candidate("atm", 0.3)]]
    with pytest.raises(CommandRefusedError, match=r"'the bank'.*bank, similarity 0\.49") as no:
        POLICY.check_phrases(["the bakery", "the bank"], ranked)
    assert no.value.weakest_part == "grounding of 'the bank'"
    with pytest.raises(CommandRefusedError, match="best: none"):
        POLICY.check_phrases(["the void"], [[]])
    assert POLICY.check_phrases(["the bakery"], ranked[:1]) == [
        Part("grounding of 'the bakery'", 0.7)]


def test_a_relation_is_compared_as_the_geometric_mean_of_its_phrases() -> None:
    predicate = SpatialPredicate("a", "the bank near the park", "near", "the bank", ("the park",))
    plain = SpatialPredicate("b", "the cafe", figure="the cafe")

    def grounding(symbol: str, expression: str, score: float) -> SymbolGrounding:
        return SymbolGrounding(symbol, expression, "x", score)

    parts = POLICY.check_groundings(
        [predicate, plain], [grounding("a", predicate.expression, 0.36),
                             grounding("b", "the cafe", 0.5)])
    assert parts[0].confidence == pytest.approx(0.6) and parts[1].confidence == 0.5
    with pytest.raises(CommandRefusedError, match="grounds only weakly") as refusal:
        POLICY.check_groundings([predicate], [grounding("a", predicate.expression, 0.24)])
    assert refusal.value.weakest_part == "grounding of 'the bank near the park'"


@pytest.mark.parametrize("field", ["min_translation_confidence", "min_grounding_similarity"])
@pytest.mark.parametrize("value", [-0.1, 1.5])
def test_thresholds_outside_zero_one_are_rejected(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        AcceptancePolicy(**{field: value})


def test_weakest_part() -> None:
    assert weakest([Part("translation", 0.9), Part("grounding of 'x'", 0.6),
                    Part("grounding of 'y'", 0.6)]) == Part("grounding of 'x'", 0.6)
    assert weakest([]) == Part("", 1.0)


# --- the pipeline asks the policy after each step ---------------------------------------------


class Steps:
    """Synchronous fake steps: one landmark per phrase with a fixed score."""

    def __init__(self, lifted: LiftedCommand, confidence: float, scores: dict[str, float]):
        self.lifted, self.confidence, self.scores = lifted, confidence, scores
        self.translated = 0

    def recognize(self, command: str) -> LiftedCommand:
        return self.lifted

    def translate(self, lifted_command: str) -> Translation:
        self.translated += 1
        letters = [p.symbol for p in self.lifted.predicates]
        return Translation(" & ".join(f"F {s}" for s in letters), self.confidence)

    def rank_many(self, expressions: Sequence[str], top_k: int = 10) -> list[list[Candidate]]:
        return [[Candidate(e.lower().replace(" ", "_"), self.scores[e])] for e in expressions]

    def __call__(self, predicate: SpatialPredicate, figure: Sequence[Candidate],
                 grounds: Sequence[Sequence[Candidate]], robot_xy: tuple[float, float],
                 ) -> SymbolGrounding:
        return SymbolGrounding(predicate.symbol, predicate.expression, figure[0].landmark_id,
                               figure[0].score, tuple(figure))


def _pipeline(steps: Steps, policy: AcceptancePolicy = POLICY) -> GroundingPipeline:
    return GroundingPipeline(recognizer=steps, translator=steps, ranker=steps, grounder=steps,
                             acceptance=policy)


def test_an_accepted_result_carries_its_weakest_part() -> None:
    lifted = _lifted("go to the bakery, then the bank", "go to a, then b", "the bakery",
                     "the bank")
    steps = Steps(lifted, 0.95, {"the bakery": 0.8, "the bank": 0.6})
    result = _pipeline(steps).ground(lifted.command)
    assert result.confidence == pytest.approx(0.6)
    assert result.weakest_part == "grounding of 'the bank'"
    steps.scores = {"the bakery": 0.99, "the bank": 0.99}
    steps.confidence = 0.9
    result = _pipeline(steps).ground(lifted.command)
    assert (result.weakest_part, result.confidence) == ("translation", pytest.approx(0.9))


def test_the_pipeline_refuses_soup_before_translating_it() -> None:
    lifted = _lifted("once always then Panera near north twice", "once always then a twice",
                     "Panera near north")
    steps = Steps(lifted, 0.99, {"Panera near north": 0.9})
    with pytest.raises(CommandRefusedError) as refusal:
        _pipeline(steps).ground(lifted.command)
    assert isinstance(refusal.value, GroundingError) and steps.translated == 0
    result = _pipeline(steps, AcceptancePolicy(require_verb=False)).ground(lifted.command)
    assert result.ltl == "Fpanera_near_north"


@pytest.mark.parametrize(("confidence", "score", "part"), [
    (0.5, 0.9, "translation"), (0.99, 0.3, "grounding of 'the bakery'")])
def test_the_pipeline_refuses_a_weak_part(confidence: float, score: float, part: str) -> None:
    lifted = _lifted("go to the bakery", "go to a", "the bakery")
    with pytest.raises(CommandRefusedError) as refusal:
        _pipeline(Steps(lifted, confidence, {"the bakery": score})).ground(lifted.command)
    assert refusal.value.weakest_part == part


def test_the_default_policy_is_the_calibrated_one() -> None:
    pipeline = GroundingPipeline(recognizer=None, translator=None, ranker=None,  # type: ignore
                                 grounder=None)  # type: ignore[arg-type]
    assert pipeline.acceptance == AcceptancePolicy()
    assert pipeline.acceptance.min_grounding_similarity == DEFAULT_MIN_GROUNDING_SIMILARITY


def test_importing_acceptance_imports_no_rclpy() -> None:
    code = ("import sys, lang2ltl2_grounding.core.acceptance as a; a.command_verbs('go to a'); "
            "print('rclpy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_message_carries_confidence_and_weakest_part() -> None:
    from lang2ltl2_grounding.conversions import grounded_ltl_msg

    lifted = _lifted("go to the bakery", "go to a", "the bakery")
    steps = Steps(lifted, 0.95, {"the bakery": 0.7})
    result = _pipeline(steps).ground(lifted.command)
    message = grounded_ltl_msg(result, command=lifted.command)
    assert message.success and message.confidence == pytest.approx(0.7)
    assert message.weakest_part == "grounding of 'the bakery'"
    steps.scores["the bakery"] = 0.2
    with pytest.raises(CommandRefusedError) as refusal:
        _pipeline(steps).ground(lifted.command)
    failure = grounded_ltl_msg(None, command=lifted.command, error=str(refusal.value),
                               weakest_part=refusal.value.weakest_part)
    assert not failure.success and failure.confidence == 0.0
    assert failure.weakest_part == "grounding of 'the bakery'" and "0.20" in failure.error
