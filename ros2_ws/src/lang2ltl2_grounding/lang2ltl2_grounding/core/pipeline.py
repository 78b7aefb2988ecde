"""The grounding pipeline: command -> SRER/lifting -> LT -> REG -> SPG -> grounded LTL.

This is the one orchestration of the grounding: :meth:`GroundingPipeline.ground_async` runs
the steps in the paper's order and builds the result, for every caller. The ``lang2ltl2
ground`` command and the tests call :meth:`GroundingPipeline.ground`, which drives the same
coroutine to completion without an event loop; the ``grounding`` node awaits
:meth:`GroundingPipeline.ground_async` with step objects that call the module nodes'
services, so it only converts messages.

Each step is an object behind a small protocol, so a backend (embedded, remote, or a module
node) is chosen by whoever builds the pipeline. A step method returns either its value (the
embedded backends) or an awaitable of it (the node's service adapters); the orchestration
awaits only what is awaitable, so a pipeline of synchronous steps never suspends.
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Awaitable, Coroutine, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Protocol, TypeVar, cast

from lang2ltl2_ltl.errors import FormulaError
from lang2ltl2_ltl.spot_adapter import atomic_propositions, normalize, rename_propositions

from lang2ltl2_grounding.core.acceptance import AcceptancePolicy, weakest
from lang2ltl2_grounding.core.commands import MAX_COMMAND_CHARACTERS, validate_command
from lang2ltl2_grounding.core.errors import TranslationError
from lang2ltl2_grounding.core.types import (
    Candidate,
    GroundingResult,
    LiftedCommand,
    SpatialPredicate,
    SymbolGrounding,
    Translation,
)

__all__ = [
    "DEFAULT_AMBIGUITY_MARGIN",
    "MAX_COMMAND_CHARACTERS",
    "GroundingPipeline",
    "LandmarkRankerProtocol",
    "LiftedTranslatorProtocol",
    "PredicateGrounderProtocol",
    "RecognizerProtocol",
    "check_translation",
    "ground_formula",
    "referring_phrases",
    "validate_command",
    "with_alternatives",
]

_T = TypeVar("_T")


class RecognizerProtocol(Protocol):
    """SRER + lifting."""

    def recognize(self, command: str) -> LiftedCommand | Awaitable[LiftedCommand]:
        """Return the lifted command and one predicate per symbol (or an awaitable of it)."""
        ...


class LiftedTranslatorProtocol(Protocol):
    """LT: lifted command -> lifted LTL."""

    def translate(self, lifted_command: str) -> Translation | Awaitable[Translation]:
        """Return the lifted formula in Spot infix (or an awaitable of it)."""
        ...


class LandmarkRankerProtocol(Protocol):
    """REG: phrases -> ranked landmarks, one batch per command."""

    def rank_many(
        self, expressions: Sequence[str], top_k: int = 10
    ) -> list[list[Candidate]] | Awaitable[list[list[Candidate]]]:
        """Return the top_k landmarks of each phrase, best first, in the phrases' order."""
        ...


class PredicateGrounderProtocol(Protocol):
    """SPG: predicate + candidates -> the chosen landmark."""

    def __call__(
        self,
        predicate: SpatialPredicate,
        figure_candidates: Sequence[Candidate],
        ground_candidates: Sequence[Sequence[Candidate]],
        robot_xy: tuple[float, float],
    ) -> SymbolGrounding | Awaitable[SymbolGrounding]:
        """Return the grounding of the predicate's symbol (or an awaitable of it)."""
        ...


def check_translation(lifted: LiftedCommand, translation: Translation) -> str:
    """Return the normalized lifted formula after checking it against the lifted command.

    Every symbol of the command must occur in the formula and the formula may use no other
    symbol; otherwise the translation lost or invented a referring expression.
    """
    try:
        lifted_ltl = normalize(translation.lifted_ltl)
        used = set(atomic_propositions(lifted_ltl))
    except FormulaError as error:
        raise TranslationError(f"the translator returned an invalid formula: {error}") from error
    expected = {predicate.symbol for predicate in lifted.predicates}
    missing, extra = sorted(expected - used), sorted(used - expected)
    if missing or extra:
        details = []
        if missing:
            details.append(f"it leaves out {', '.join(missing)}")
        if extra:
            details.append(f"it uses unknown symbol(s) {', '.join(extra)}")
        raise TranslationError(
            f"could not translate {lifted.lifted_command!r} reliably: the formula "
            f"{lifted_ltl!r} does not match the command ({'; '.join(details)}); rephrase the "
            "command with one clear instruction per place"
        )
    return lifted_ltl


def ground_formula(lifted_ltl: str, groundings: Sequence[SymbolGrounding]) -> str:
    """Return the grounded formula: each symbol replaced by its chosen landmark id."""
    return rename_propositions(lifted_ltl, {g.symbol: g.landmark_id for g in groundings})


def referring_phrases(predicates: Sequence[SpatialPredicate]) -> list[str]:
    """Return the phrases REG ranks for the predicates: each one's figure, then its grounds.

    A predicate without a relation ranks its whole expression as the figure.
    """
    phrases: list[str] = []
    for predicate in predicates:
        phrases.append(predicate.figure or predicate.expression)
        phrases.extend(predicate.grounds)
    return phrases


async def _resolve(value: _T | Awaitable[_T]) -> _T:
    """Return a step's value, awaiting it only when the step returned an awaitable."""
    if inspect.isawaitable(value):
        return cast(_T, await value)
    return cast(_T, value)


def _complete_without_suspending(coroutine: Coroutine[Any, Any, _T]) -> _T:
    """Run a coroutine to its end in one step; refuse one that would wait for something."""
    try:
        coroutine.send(None)
    except StopIteration as stop:
        return cast(_T, stop.value)
    coroutine.close()
    raise RuntimeError(
        "GroundingPipeline.ground: a step returned an awaitable that did not complete at "
        "once; ground with synchronous steps, or await ground_async() under an event loop "
        "or an rclpy executor"
    )


#: Default of ``GroundingPipeline.ambiguity_margin`` (and the grounding node's parameter).
DEFAULT_AMBIGUITY_MARGIN = 0.05


def with_alternatives(grounding: SymbolGrounding, margin: float) -> SymbolGrounding:
    """Return ``grounding`` with its close alternatives listed.

    They are the other candidates, best first, whose score is at least the chosen landmark's
    minus ``margin`` (a score difference; 0 lists exact ties). The chosen landmark stays the
    grounding; the alternatives let an interface ask "which cafe?" when two landmarks fit
    the expression almost equally well.
    """
    floor = float(grounding.score) - margin - 1e-9  # float noise: a tie is a tie
    close = tuple(candidate for candidate in grounding.candidates
                  if candidate.landmark_id != grounding.landmark_id and candidate.score >= floor)
    return replace(grounding, alternatives=close)


def _elapsed_ms(since: float) -> float:
    return (time.perf_counter() - since) * 1e3


@dataclass
class GroundingPipeline:
    """The whole grounding, one step object per module of the paper."""

    recognizer: RecognizerProtocol
    translator: LiftedTranslatorProtocol
    ranker: LandmarkRankerProtocol
    grounder: PredicateGrounderProtocol
    map_name: str = ""
    top_k: int = 10
    #: What each part must show for the command to be accepted (core/acceptance.py).
    acceptance: AcceptancePolicy = field(default_factory=AcceptancePolicy)
    #: Candidates scoring within this of the chosen landmark are listed as its alternatives.
    ambiguity_margin: float = DEFAULT_AMBIGUITY_MARGIN
    #: The map's landmark names that hold symbols ('Emporio "U"'): the acceptance check does
    #: not call those symbols stray in a phrase that names the landmark.
    symbol_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not 0.0 <= self.ambiguity_margin <= 1.0:
            raise ValueError(
                f"ambiguity_margin must be in [0, 1] (a score difference), got "
                f"{self.ambiguity_margin}; 0 lists exact ties only"
            )

    def ground(self, command: str, robot_xy: tuple[float, float] = (0.0, 0.0)) -> GroundingResult:
        """Ground one command with synchronous steps; the same orchestration as ground_async.

        Raises a GroundingError subclass with a sentence on failure, and RuntimeError when a
        step returns an awaitable that does not complete at once (await ground_async then).
        """
        return _complete_without_suspending(self.ground_async(command, robot_xy))

    async def ground_async(
        self, command: str, robot_xy: tuple[float, float] = (0.0, 0.0)
    ) -> GroundingResult:
        """Ground one command, awaiting each step that returns an awaitable.

        Validates the command, runs SRER + lifting, LT and its check against the lifted
        command, REG (one batch for every phrase of the command) and SPG (one call per
        predicate, in order), and substitutes the chosen landmarks into the lifted formula.
        After each step ``acceptance`` checks its part (the phrases and the task, the
        translation's confidence, each grounding's similarity) and refuses the command with a
        CommandRefusedError naming a part too weak to stand behind; the result's
        ``confidence`` and ``weakest_part`` are those of its weakest part. Records each step's
        wall time in ``timings_ms``. Raises a GroundingError subclass with a sentence on
        failure, or whatever a step raises.
        """
        timings: dict[str, float] = {}
        started = time.perf_counter()
        text = validate_command(command)
        lifted = await _resolve(self.recognizer.recognize(text))
        self.acceptance.check_lifted(lifted, self.symbol_names)
        timings["srer_ms"] = _elapsed_ms(started)

        step = time.perf_counter()
        translation = await _resolve(self.translator.translate(lifted.lifted_command))
        lifted_ltl = check_translation(lifted, translation)
        parts = [self.acceptance.check_translation(lifted, translation)]
        timings["lt_ms"] = _elapsed_ms(step)

        step = time.perf_counter()
        phrases = referring_phrases(lifted.predicates)
        ranked = await _resolve(self.ranker.rank_many(phrases, self.top_k)) if phrases else []
        if len(ranked) != len(phrases):
            raise RuntimeError(
                f"the landmark ranker answered {len(ranked)} candidate lists for "
                f"{len(phrases)} phrases ({phrases!r})"
            )
        parts += self.acceptance.check_phrases(phrases, ranked)
        timings["reg_ms"] = _elapsed_ms(step)

        step = time.perf_counter()
        candidates = iter(ranked)
        groundings: list[SymbolGrounding] = []
        for predicate in lifted.predicates:
            figure_candidates = next(candidates)
            ground_candidates = [next(candidates) for _ in predicate.grounds]
            grounding = await _resolve(
                self.grounder(predicate, figure_candidates, ground_candidates, robot_xy))
            groundings.append(with_alternatives(grounding, self.ambiguity_margin))
        parts += self.acceptance.check_groundings(lifted.predicates, groundings)
        timings["spg_ms"] = _elapsed_ms(step)

        ltl = ground_formula(lifted_ltl, groundings)
        least = weakest(parts)
        timings["total_ms"] = _elapsed_ms(started)
        return GroundingResult(
            command=text,
            lifted_command=lifted.lifted_command,
            lifted_ltl=lifted_ltl,
            ltl=ltl,
            predicates=lifted.predicates,
            groundings=tuple(groundings),
            map_name=self.map_name,
            timings_ms=timings,
            confidence=least.confidence,
            weakest_part=least.name,
        )

    def with_map(self, ranker: LandmarkRankerProtocol, map_name: str) -> GroundingPipeline:
        """Return a copy of the pipeline grounding in another map."""
        return replace(self, ranker=ranker, map_name=map_name)
