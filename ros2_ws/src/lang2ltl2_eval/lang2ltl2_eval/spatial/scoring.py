"""Scoring of the Table 1 harness: every stage of the grounding on one case, in-process.

For each case (:class:`~lang2ltl2_eval.spatial.cases.EvalCase`) :class:`CaseScorer` runs, with
one map's steps (:class:`~lang2ltl2_eval.spatial.steps.MapSteps`):

- ``srer``: the recognizer on the command; exact predicates and lifted command
  (:mod:`.metrics`);
- ``lt``: the translator on the TRUE lifted command, Spot-equivalent to the true lifted formula;
- ``reg``: the ranker's top 10 for every true figure and ground phrase (``rank_many``), and
  where the true landmark ranked;
- ``spg``: the grounder on the TRUE predicates with REG's top 10 of their phrases: the true
  landmark for every symbol; ``spg_end_to_end``: the same from SRER's own predicates;
- ``full_system``: ``GroundingPipeline.ground(command, robot_xy)`` Spot-equivalent to the true
  grounded formula; a refusal is wrong.

Before scoring a batch, every phrase REG will rank is embedded in one batch (the embedders keep
a per-text cache), so the ranker's one-phrase queries cost no forward pass. With ablation
variants, REG and the full system run again with each variant's ranker.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from functools import lru_cache
from typing import Any

from lang2ltl2_grounding.core.acceptance import ACCEPT_ALL
from lang2ltl2_grounding.core.errors import CommandRefusedError, GroundingError
from lang2ltl2_grounding.core.pipeline import GroundingPipeline, referring_phrases
from lang2ltl2_grounding.core.types import (
    Candidate,
    LiftedCommand,
    SpatialPredicate,
    SymbolGrounding,
    Translation,
)

from lang2ltl2_eval.spatial.cases import EvalCase
from lang2ltl2_eval.spatial.metrics import CaseOutcome, PhraseOutcome, srer_matches
from lang2ltl2_eval.spatial.steps import MapSteps

__all__ = ["CaseScorer", "equivalent"]


@lru_cache(maxsize=65536)
def equivalent(first: str, second: str) -> bool:
    """Return whether Spot finds two formulas equivalent (False when either does not parse)."""
    from lang2ltl2_ltl.errors import FormulaError
    from lang2ltl2_ltl.spot_adapter import are_equivalent

    try:
        return are_equivalent(first, second)
    except (FormulaError, SyntaxError, RuntimeError, ValueError):
        return False


def _truth_predicates(case: EvalCase) -> list[SpatialPredicate]:
    return [SpatialPredicate(symbol=e.symbol, expression=e.text, relation=e.relation,
                             figure=e.figure, grounds=tuple(e.grounds))
            for e in case.expressions]


def _truth_phrases(case: EvalCase) -> list[tuple[str, str, str, str]]:
    """Return (symbol, role, phrase, true landmark) of every phrase REG ranks, pipeline order."""
    found: list[tuple[str, str, str, str]] = []
    for expression, predicate in zip(case.expressions, _truth_predicates(case), strict=True):
        figure_phrase, *ground_phrases = referring_phrases([predicate])
        found.append((expression.symbol, "figure", figure_phrase, expression.figure_landmark))
        for phrase, landmark in zip(ground_phrases, expression.ground_landmarks, strict=True):
            found.append((expression.symbol, "ground", phrase, landmark))
    return found


def _clean(phrase: str) -> str:
    return " ".join(str(phrase).split())


def _rank_all(ranker: Any, phrases: Sequence[str], top_k: int
              ) -> list[tuple[list[Candidate], str]]:
    """Return (candidates, refusal) per phrase: one rank_many batch, per phrase on a refusal."""
    if not phrases:
        return []
    try:
        return [(list(c), "") for c in ranker.rank_many(list(phrases), top_k)]
    except GroundingError:
        pass
    results: list[tuple[list[Candidate], str]] = []
    for phrase in phrases:
        try:
            results.append((list(ranker.rank_many([phrase], top_k)[0]), ""))
        except GroundingError as error:
            results.append(([], str(error)))
    return results


def _ground_all(grounder: Any, predicates: Sequence[SpatialPredicate],
                ranked: Sequence[tuple[list[Candidate], str]], robot_xy: tuple[float, float]
                ) -> dict[str, SymbolGrounding | str]:
    """Return each symbol's SPG choice (or its refusal), candidates in referring_phrases order."""
    choices: dict[str, SymbolGrounding | str] = {}
    lists = iter(ranked)
    for predicate in predicates:
        figure = next(lists)
        grounds = [next(lists) for _ in predicate.grounds]
        refusal = next((error for _, error in (figure, *grounds) if error), "")
        if refusal:
            choices[predicate.symbol] = f"REG: {refusal}"
            continue
        try:
            choices[predicate.symbol] = grounder(
                predicate, figure[0], [g[0] for g in grounds], robot_xy)
        except GroundingError as error:
            choices[predicate.symbol] = str(error)
    return choices


def _choice_ids(choices: dict[str, SymbolGrounding | str]) -> dict[str, str | None]:
    return {symbol: (c.landmark_id if isinstance(c, SymbolGrounding) else None)
            for symbol, c in choices.items()}


def _choices_detail(choices: dict[str, SymbolGrounding | str]) -> dict[str, Any]:
    return {symbol: ({"landmark": c.landmark_id, "score": round(c.score, 4)}
                     if isinstance(c, SymbolGrounding) else {"landmark": None, "error": c})
            for symbol, c in choices.items()}


def _predicate_detail(predicate: SpatialPredicate) -> dict[str, Any]:
    return {"symbol": predicate.symbol, "expression": predicate.expression,
            "relation": predicate.relation, "figure": predicate.figure,
            "grounds": list(predicate.grounds)}


class CaseScorer:
    """Score cases over one map's steps (:meth:`score_batch`), stage by stage."""

    def __init__(self, steps: MapSteps, top_k: int = 10,
                 ablation: Sequence[str] = (), timings: dict[str, float] | None = None) -> None:
        self.steps = steps
        self.top_k = top_k
        self.ablation = [variant for variant in ablation if variant != "both"]
        self.timings = timings if timings is not None else {}

    def _time(self, name: str, since: float) -> None:
        self.timings[name] = self.timings.get(name, 0.0) + time.perf_counter() - since

    def prepare(self, cases: Sequence[EvalCase]) -> None:
        """Run SRER on every command, batch LT on every lifted command, embed every phrase."""
        started = time.perf_counter()
        answers = [self.steps.recognizer.answer(case.command) for case in cases]
        self._time("srer_s", started)
        started = time.perf_counter()
        lifted = [case.lifted_command for case in cases]
        lifted += [a.lifted_command for a in answers if isinstance(a, LiftedCommand)]
        self.steps.translator.prefetch(lifted)
        self._time("lt_s", started)
        started = time.perf_counter()
        phrases = {_clean(p) for case in cases for _, _, p, _ in _truth_phrases(case)}
        for answer in answers:
            if isinstance(answer, LiftedCommand):
                phrases.update(_clean(p) for p in referring_phrases(answer.predicates))
        embedder = self.steps.embedder
        if embedder is not None and phrases:
            embedder.embed(sorted(p for p in phrases if p))
        self._time("embed_s", started)

    def score_batch(self, cases: Sequence[EvalCase],
                    progress: Callable[[int], None] | None = None) -> list[CaseOutcome]:
        """Return the outcome of each case, in order (``progress(1)`` after each)."""
        self.prepare(cases)
        outcomes = []
        for case in cases:
            outcomes.append(self.score(case))
            if progress is not None:
                progress(1)
        return outcomes

    def score(self, case: EvalCase) -> CaseOutcome:
        """Return the outcome of one case (the stages as the module docstring describes)."""
        steps = self.steps
        details: dict[str, Any] = {}
        started = time.perf_counter()

        # SRER + lifting
        recognized = steps.recognizer.answer(case.command)
        if isinstance(recognized, LiftedCommand):
            srer_right = srer_matches(recognized.predicates, recognized.lifted_command,
                                      case.expressions, case.lifted_command)
            details["srer"] = {"lifted_command": recognized.lifted_command, "predicates": [
                _predicate_detail(p) for p in recognized.predicates]}
        else:
            srer_right = False
            details["srer"] = {"error": str(recognized)}

        # LT on the true lifted command
        translated = steps.translator.answer(case.lifted_command)
        if isinstance(translated, Translation):
            lt_right = equivalent(translated.lifted_ltl, case.lifted_ltl)
            details["lt"] = {"lifted_ltl": translated.lifted_ltl,
                             "confidence": translated.confidence}
        else:
            lt_right = False
            details["lt"] = {"error": str(translated)}

        # REG on the true phrases, SPG on the true predicates
        truth = _truth_phrases(case)
        ranked = _rank_all(steps.ranker, [p for _, _, p, _ in truth], self.top_k)
        phrases = [self._phrase(item, result) for item, result in zip(truth, ranked, strict=True)]
        details["reg"] = [{"phrase": p.phrase, "truth": p.truth_landmark, "rank": p.rank,
                           "top10": p.candidates, **({"error": p.error} if p.error else {})}
                          for p in phrases]
        choices = _ground_all(steps.grounder, _truth_predicates(case), ranked, case.robot_xy)
        spg_right = _choice_ids(choices) == case.groundings
        details["spg"] = _choices_detail(choices)

        # SPG end to end: REG and SPG on SRER's own predicates
        spg_e2e_right = False
        if isinstance(recognized, LiftedCommand):
            own = _rank_all(steps.ranker, referring_phrases(recognized.predicates), self.top_k)
            own_choices = _ground_all(steps.grounder, recognized.predicates, own, case.robot_xy)
            # SRER names symbols in order of appearance; compare the choices in that order
            spg_e2e_right = list(_choice_ids(own_choices).values()) == [
                e.figure_landmark for e in case.expressions]
            details["spg_end_to_end"] = _choices_detail(own_choices)

        # the whole pipeline
        full_right, details["full_system"] = self._full_system(steps.pipeline, case)
        ablation: dict[str, dict[str, Any]] = {}
        if self.ablation:
            ablation["both"] = {"ranks": [p.rank for p in phrases], "full_system": full_right}
        for variant in self.ablation:
            ranker = steps.variant_ranker(variant)
            variant_ranked = _rank_all(ranker, [p for _, _, p, _ in truth], self.top_k)
            right, _ = self._full_system(steps.variant_pipeline(variant), case)
            ablation[variant] = {
                "ranks": [self._phrase(item, result).rank
                          for item, result in zip(truth, variant_ranked, strict=True)],
                "full_system": right}
        self._time("score_s", started)
        return CaseOutcome(
            case_id=case.id, city=case.city, seed=case.seed, source=case.source,
            sre_count=len(case.expressions), srer=srer_right, lt=lt_right, spg=spg_right,
            spg_end_to_end=spg_e2e_right, full_system=full_right, phrases=phrases,
            details=details, ablation=ablation,
            image_objects=any(e.modality == "image" or "image" in e.ground_modalities
                              for e in case.expressions))

    @staticmethod
    def _phrase(item: tuple[str, str, str, str],
                result: tuple[list[Candidate], str]) -> PhraseOutcome:
        symbol, role, phrase, landmark = item
        candidates, error = result
        ids = [c.landmark_id for c in candidates]
        rank = ids.index(landmark) + 1 if landmark and landmark in ids else None
        return PhraseOutcome(symbol=symbol, role=role, phrase=phrase, truth_landmark=landmark,
                             rank=rank, error=error,
                             candidates=[(c.landmark_id, round(float(c.score), 4))
                                         for c in candidates])

    @staticmethod
    def _full_system(pipeline: GroundingPipeline, case: EvalCase) -> tuple[bool, dict[str, Any]]:
        try:
            result = pipeline.ground(case.command, case.robot_xy)
        except CommandRefusedError as error:
            # would the command have been grounded right without the acceptance checks?
            right, _ = CaseScorer._full_system(replace(pipeline, acceptance=ACCEPT_ALL), case)
            return False, {"refusal": str(error), "kind": type(error).__name__,
                           "weakest_part": error.weakest_part,
                           "right_without_acceptance": right}
        except GroundingError as error:
            return False, {"refusal": str(error), "kind": type(error).__name__}
        except Exception as error:  # a crash is scored wrong and shown, not hidden
            return False, {"crash": f"{type(error).__name__}: {error}"}
        return equivalent(result.ltl, case.ltl), {"ltl": result.ltl,
                                                  "lifted_ltl": result.lifted_ltl}
