"""Scoring rules of the Table 1 harness: what counts as right at each stage, and the averages.

One :class:`CaseOutcome` holds what every stage returned for one case and whether it was right;
this module holds the rules that decide "right" and the aggregation, with no model in sight, so
the tests can check them on hand-made outcomes.

Exact match of SRER (``srer``): the recognizer's predicates, in order, equal the truth's, and
the lifted command has the truth's symbols in the same places. Two predicates are equal when
their relations are the same canonical relation (:func:`canonical_relation`:
``lookup_relation``, "across from" -> "opposite to"), or two of the near family, which SPG
grounds with one geometry (:func:`same_relation`: "the nightclub by Klaus K" said, "near"
meant), and their figure and ground phrases are
equal after :func:`normalize_phrase`; for an expression without a relation the figure is the
whole expression when no figure is given. Symbol letters are a naming, not an answer: the
recognizer names symbols in order of appearance (a, b, c...), while a generated case keeps the
letters of the LT test row it came from ("reach a, c and b"), so the k-th predicted symbol is
renamed to the k-th true one and the lifted commands must then be equal after
:func:`normalize_lifted` (same words, the symbols in the same places).

``normalize_phrase``: Unicode NFKC, lower case, every run of whitespace one space, punctuation
and whitespace stripped from both ends, whitespace next to punctuation inside removed (the
tagger's tokens come back as "Creativo ! Academy"), then one leading article ("the", "a",
"an") dropped: "The red car," -> "red car", "Creativo! Academy" -> "creativo!academy".

Averages: a stage's accuracy for one seed is the mean over that seed's cases (REG: over the
seed's truth phrases, every figure and ground phrase of every case); a city's figure is the mean
and the population standard deviation (ddof 0) of its per-seed accuracies; the overall figure
pools every city's cases of a seed first, then takes the mean and standard deviation over seeds.
"""

from __future__ import annotations

import re
import statistics
import unicodedata
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from lang2ltl2_grounding.core.relations import NEAR_RELATIONS, lookup_relation

__all__ = [
    "CASE_METRICS",
    "FAILURE_STAGES",
    "METRICS",
    "REG_TOP_K",
    "CaseOutcome",
    "PhraseOutcome",
    "canonical_relation",
    "lifted_matches",
    "mean_std",
    "normalize_lifted",
    "normalize_phrase",
    "predicate_matches",
    "predicates_match",
    "same_relation",
    "seed_accuracy",
    "srer_matches",
    "summarize",
    "summarize_run",
]

#: The top-k cut-offs of REG reported (the paper's top 1, 5 and 10).
REG_TOP_K: tuple[int, ...] = (1, 5, 10)
#: Metrics decided once per case.
CASE_METRICS: tuple[str, ...] = ("srer", "lt", "spg", "spg_end_to_end", "full_system")
#: Every metric of Table 1, in the order of the JSON and the table.
METRICS: tuple[str, ...] = (
    "srer", "reg_top1", "reg_top5", "reg_top10", "spg", "spg_end_to_end", "lt", "full_system")
#: Stages in pipeline order, for "the stage that failed first"; "full_system" when every stage
#: was right on its own but the whole pipeline was not; "spg_end_to_end" when only SPG from
#: SRER's predicates was wrong (the whole formula still equivalent, e.g. "F a & F b" swapped).
FAILURE_STAGES: tuple[str, ...] = ("srer", "lt", "reg", "spg", "full_system", "spg_end_to_end")

_ARTICLES = ("the", "a", "an")
_EDGE_PUNCTUATION = " \t\n\r.,;:!?\"'()[]{}`"


def normalize_phrase(phrase: str) -> str:
    """Return a phrase as SRER's exact match compares it (see the module docstring)."""
    text = unicodedata.normalize("NFKC", str(phrase)).lower()
    text = re.sub(r"\s+", " ", text).strip(_EDGE_PUNCTUATION)
    text = re.sub(r"\s*([^\w\s])\s*", r"\1", text)
    first, _, rest = text.partition(" ")
    if first in _ARTICLES and rest:
        text = rest.strip(_EDGE_PUNCTUATION)
    return text


def canonical_relation(relation: str) -> str:
    """Return the canonical relation of a phrasing, or the phrasing itself lower-cased."""
    text = re.sub(r"\s+", " ", str(relation).strip().lower())
    if not text:
        return ""
    return lookup_relation(text) or text


def same_relation(relation: str, truth_relation: str) -> bool:
    """Return whether two relation phrasings are one predicate (module docstring).

    The same canonical relation, or two of the near family (``NEAR_RELATIONS``: near, next
    to, adjacent to, close to, by), which are one geometry, a distance test only.
    """
    first, second = canonical_relation(relation), canonical_relation(truth_relation)
    return first == second or (first in NEAR_RELATIONS and second in NEAR_RELATIONS)


def normalize_lifted(lifted_command: str, symbols: Iterable[str]) -> str:
    """Return a lifted command as compared: lower case, words only, no "the"/"an" before a symbol.

    Punctuation becomes a space, and an article directly before a symbol is dropped, so "Go to
    the a, then b." and "go to a then b" are equal; the words and the symbols' places must agree.
    The article "an" counts as "a": the lifting writes a standalone article "a" as "an"
    (``core/srer/lifting.py``), so that every "a" of a lifted command is the symbol, and
    "grab an cup at a" is the command "grab a cup at a".
    """
    marks = set(symbols)
    words = re.sub(r"[^\w\s]", " ", unicodedata.normalize("NFKC", lifted_command).lower()).split()
    kept: list[str] = []
    for index, word in enumerate(words):
        following = words[index + 1] if index + 1 < len(words) else ""
        if word in ("the", "an") and following in marks:
            continue
        kept.append("a" if word == "an" else word)
    return " ".join(kept)


def _figure_phrase(relation: str, figure: str, expression: str) -> str:
    return figure if (figure or relation) else expression


def predicate_matches(
    relation: str, figure: str, grounds: Sequence[str], expression: str,
    truth_relation: str, truth_figure: str, truth_grounds: Sequence[str], truth_text: str,
) -> bool:
    """Return whether one recognized predicate equals its truth (module docstring's rule)."""
    if not same_relation(relation, truth_relation):
        return False
    if normalize_phrase(_figure_phrase(relation, figure, expression)) != normalize_phrase(
            _figure_phrase(truth_relation, truth_figure, truth_text)):
        return False
    return [normalize_phrase(g) for g in grounds] == [normalize_phrase(g) for g in truth_grounds]


def predicates_match(predicted: Sequence[Any], truth: Sequence[Any]) -> bool:
    """Return whether SpatialPredicate-like ``predicted`` equal ExpressionTruth-like ``truth``.

    ``predicted`` items have ``relation, figure, grounds, expression``; ``truth`` items
    ``relation, figure, grounds, text``. Same length, same order, each equal (the symbols'
    letters are checked by :func:`srer_matches`, through the lifted command).
    """
    if len(predicted) != len(truth):
        return False
    return all(
        predicate_matches(p.relation, p.figure, p.grounds, p.expression,
                          t.relation, t.figure, t.grounds, t.text)
        for p, t in zip(predicted, truth, strict=True))


def lifted_matches(predicted: str, truth: str, symbols: Iterable[str],
                   renaming: Mapping[str, str] | None = None) -> bool:
    """Return whether two lifted commands are equal after :func:`normalize_lifted`.

    ``renaming`` maps the predicted command's symbols to the truth's first (a symbol it does
    not name stays as it is); ``symbols`` are the truth's.
    """
    marks = tuple(symbols)
    words = normalize_lifted(predicted, (*marks, *(renaming or {}))).split()
    if renaming:
        words = [renaming.get(word, word) for word in words]
    return " ".join(words) == normalize_lifted(truth, marks)


def srer_matches(predicted_predicates: Sequence[Any], predicted_lifted: str,
                 truth_expressions: Sequence[Any], truth_lifted: str) -> bool:
    """Return SRER's exact match: predicates in order, then the lifted command (docstring)."""
    if not predicates_match(predicted_predicates, truth_expressions):
        return False
    renaming = {p.symbol: t.symbol
                for p, t in zip(predicted_predicates, truth_expressions, strict=True)}
    if len(set(renaming.values())) != len(renaming) or len(renaming) != len(truth_expressions):
        return False
    symbols = [t.symbol for t in truth_expressions]
    return lifted_matches(predicted_lifted, truth_lifted, symbols, renaming)


@dataclass
class PhraseOutcome:
    """REG on one truth phrase: where the truth landmark ranked among the top 10."""

    symbol: str
    role: str  # "figure" or "ground"
    phrase: str
    truth_landmark: str
    #: 1-based rank of the truth landmark in the candidates, None when it is not among them.
    rank: int | None
    candidates: list[tuple[str, float]] = field(default_factory=list)
    #: The ranker's refusal (no landmark above the minimum similarity), if any.
    error: str = ""

    @property
    def words(self) -> int:
        """Return the phrase's length in words."""
        return len(self.phrase.split())

    def hit(self, k: int) -> bool:
        """Return whether the truth landmark is among the top ``k``."""
        return self.rank is not None and self.rank <= k


@dataclass
class CaseOutcome:
    """What every stage returned for one case, and whether each was right.

    ``details`` holds what the failure files show per stage (SRER's predicates and lifted
    command, LT's formula, SPG's choice per symbol, the pipeline's formula or refusal);
    ``ablation`` holds, per landmark-text variant, the truth phrases' REG ranks and whether the
    full system was right.
    """

    case_id: str
    city: str
    seed: int
    source: str
    sre_count: int
    srer: bool
    lt: bool
    spg: bool
    spg_end_to_end: bool
    full_system: bool
    phrases: list[PhraseOutcome] = field(default_factory=list)
    details: dict[str, Any] = field(default_factory=dict)
    ablation: dict[str, dict[str, Any]] = field(default_factory=dict)
    #: Whether an expression names an image-only object, as figure or ground (modality
    #: "image": no name, no tags, only pixels; offline, no model names its category).
    image_objects: bool = False

    @property
    def reg(self) -> bool:
        """Return whether every truth phrase has its landmark among the top 10."""
        return all(phrase.hit(10) for phrase in self.phrases)

    @property
    def failed(self) -> bool:
        """Return whether any stage, or the whole pipeline, was wrong."""
        return self.first_failure is not None

    @property
    def first_failure(self) -> str | None:
        """Return the first wrong stage in pipeline order (FAILURE_STAGES), None if all right."""
        for stage, right in (("srer", self.srer), ("lt", self.lt), ("reg", self.reg),
                             ("spg", self.spg), ("full_system", self.full_system),
                             ("spg_end_to_end", self.spg_end_to_end)):
            if not right:
                return stage
        return None

    def to_dict(self) -> dict[str, Any]:
        """Return the outcome as JSON-ready data."""
        data = asdict(self)
        data["first_failure"] = self.first_failure
        return data


def seed_accuracy(outcomes: Sequence[CaseOutcome], metric: str) -> float | None:
    """Return the accuracy of ``metric`` over some outcomes (one seed), None with nothing to score.

    Case metrics average over cases; ``reg_topK`` averages over every truth phrase of the cases.
    """
    if metric.startswith("reg_top"):
        k = int(metric.removeprefix("reg_top"))
        hits = [phrase.hit(k) for outcome in outcomes for phrase in outcome.phrases]
        return sum(hits) / len(hits) if hits else None
    if metric not in CASE_METRICS:
        raise ValueError(f"unknown metric {metric!r}; known: {', '.join(METRICS)}")
    values = [bool(getattr(outcome, metric)) for outcome in outcomes]
    return sum(values) / len(values) if values else None


def mean_std(values: Iterable[float | None]) -> dict[str, float | None]:
    """Return ``{mean, std}`` of the values that are not None (population std; None if empty)."""
    present = [float(value) for value in values if value is not None]
    if not present:
        return {"mean": None, "std": None}
    return {"mean": statistics.fmean(present), "std": statistics.pstdev(present)}


def summarize(by_seed: Mapping[int, Sequence[CaseOutcome]],
              metrics: Sequence[str] = METRICS) -> dict[str, Any]:
    """Return ``{metric: {mean, std}}`` over seeds, plus ``n_commands`` and ``n_phrases``."""
    summary: dict[str, Any] = {
        metric: mean_std(seed_accuracy(list(by_seed[seed]), metric) for seed in sorted(by_seed))
        for metric in metrics}
    summary["n_commands"] = sum(len(cases) for cases in by_seed.values())
    summary["n_phrases"] = sum(len(o.phrases) for cases in by_seed.values() for o in cases)
    summary["n_seeds"] = len(by_seed)
    return summary


def summarize_run(outcomes: Iterable[CaseOutcome],
                  metrics: Sequence[str] = METRICS) -> dict[str, Any]:
    """Return ``{"cities": {city: summary}, "overall": summary}`` (see :func:`summarize`).

    Cities keep the order in which they first appear; ``overall`` pools every city's cases of a
    seed before averaging over seeds.
    """
    by_city: dict[str, dict[int, list[CaseOutcome]]] = {}
    pooled: dict[int, list[CaseOutcome]] = defaultdict(list)
    for outcome in outcomes:
        by_city.setdefault(outcome.city, defaultdict(list))[outcome.seed].append(outcome)
        pooled[outcome.seed].append(outcome)
    return {
        "cities": {city: summarize(seeds, metrics) for city, seeds in by_city.items()},
        "overall": summarize(pooled, metrics),
    }
