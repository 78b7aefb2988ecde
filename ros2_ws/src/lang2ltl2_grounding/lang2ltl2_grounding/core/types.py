"""Value types passed between the grounding steps (SRER -> LT -> REG -> SPG -> grounded LTL)."""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = [
    "Candidate",
    "GroundingResult",
    "LiftedCommand",
    "SpatialPredicate",
    "SymbolGrounding",
    "Translation",
]

#: Lifted symbols in the order Lang2LTL assigns them.
LIFTED_SYMBOLS: tuple[str, ...] = ("a", "b", "c", "d", "h")


@dataclass(frozen=True)
class SpatialPredicate:
    """One referring expression: ``{relation: (figure, grounds...)}`` and the symbol lifting it.

    ``relation`` is empty when the expression names a landmark directly ("the bakery"); then
    ``figure`` is the whole expression and ``grounds`` is empty.
    """

    symbol: str
    expression: str
    relation: str = ""
    figure: str = ""
    grounds: tuple[str, ...] = ()


@dataclass(frozen=True)
class LiftedCommand:
    """Result of SRER + lifting: the command with each expression replaced by its symbol."""

    command: str
    lifted_command: str
    predicates: tuple[SpatialPredicate, ...]


@dataclass(frozen=True)
class Translation:
    """Result of lifted translation: a Spot infix formula over lifted symbols."""

    lifted_ltl: str
    #: In [0, 1]; the embedded model reports its mean token probability.
    confidence: float = 1.0
    #: The pieces of the command translated one by one and conjoined (its clauses, or an
    #: avoidance sentence and the rest), in order; empty when the command was read whole.
    parts: tuple[str, ...] = ()


@dataclass(frozen=True)
class Candidate:
    """A landmark scored for a phrase."""

    landmark_id: str
    score: float


@dataclass(frozen=True)
class SymbolGrounding:
    """The landmark chosen for one symbol, with the candidates considered."""

    symbol: str
    expression: str
    landmark_id: str
    score: float
    candidates: tuple[Candidate, ...] = ()
    #: The other candidates within the pipeline's ambiguity margin of the chosen one's score,
    #: best first; empty when the choice is clear (the chosen landmark is grounded anyway).
    alternatives: tuple[Candidate, ...] = ()


@dataclass(frozen=True)
class GroundingResult:
    """The whole grounding of a command."""

    command: str
    lifted_command: str
    lifted_ltl: str
    ltl: str
    predicates: tuple[SpatialPredicate, ...]
    groundings: tuple[SymbolGrounding, ...]
    map_name: str = ""
    timings_ms: dict[str, float] = field(default_factory=dict)
    #: How far the system stands behind the result, in [0, 1]: the lowest of its parts'
    #: confidences (the translator's, each phrase's and grounding's similarity).
    confidence: float = 1.0
    #: The part that set ``confidence`` ("translation", "grounding of 'the cafe'", ...).
    weakest_part: str = ""
