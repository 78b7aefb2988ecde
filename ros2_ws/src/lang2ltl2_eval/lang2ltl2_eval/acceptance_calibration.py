"""Calibrate the grounding's acceptance thresholds on held-out data, and print the calibration.

``python -m lang2ltl2_eval.acceptance_calibration`` prints, for each threshold of
``lang2ltl2_grounding.core.acceptance`` (the grounding node's parameters):

- ``min_translation_confidence``: the shipped LT ensemble's confidences on the held-out
  validation data (the utterance split's validation rows, compositions of them and the phrasing
  validation set), for right and wrong answers, and the threshold: the ``--quantile`` (default
  0.1%) quantile of the right answers' confidences, rounded down to two decimals. A command
  has several parts (its translation, two or three phrases and groundings), each refusing up
  to that share of right ones, so the share per part is kept well under the 1% of commands.
  Validation data only: the test sets stay unseen, as for every other choice about the model.
- ``min_grounding_similarity``: the similarities of REG's best landmark for every true phrase,
  and of SPG's chosen landmark for every true predicate (a relation's product as the geometric
  mean of its phrases', as acceptance compares it), on generated cases of maps that the
  false-refusal measurement (``lang2ltl2 eval --cities city1,...,city4``) does not use
  (``--maps``, default boston, auckland, blackstone and helsinki; two seeds); the floor is the
  same quantile of the right groundings' similarities, rounded down.
- the verb check: how many rows of the LT training data (never the evaluation sets) have no
  verb outside their places, and examples.

For each threshold it also prints the share of wrong answers it would refuse. The defaults in
``core/acceptance.py`` are set from this output by hand (a change is a reviewed edit).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from typing import Any

__all__ = ["floor_of", "main", "quantile"]


def quantile(values: Sequence[float], q: float) -> float:
    """Return the ``q`` quantile (0..1) of the values, linear between order statistics."""
    if not values:
        raise ValueError("no values to take a quantile of")
    ordered = sorted(values)
    position = q * (len(ordered) - 1)
    low = math.floor(position)
    high = min(low + 1, len(ordered) - 1)
    return ordered[low] + (ordered[high] - ordered[low]) * (position - low)


def floor_of(values: Sequence[float], q: float) -> float:
    """Return the ``q`` quantile of the values rounded down to two decimals (a threshold)."""
    return math.floor(quantile(values, q) * 100 + 1e-9) / 100


def _refused(right: Sequence[float], wrong: Sequence[float], threshold: float, label: str
             ) -> str:
    below_right = sum(value < threshold for value in right)
    below_wrong = sum(value < threshold for value in wrong)
    return (f"    {label} {threshold:.2f}: refuses {below_right}/{len(right)} right "
            f"({100 * below_right / max(len(right), 1):.2f}%) and {below_wrong}/"
            f"{len(wrong)} wrong ({100 * below_wrong / max(len(wrong), 1):.2f}%)")


def _describe(name: str, right: Sequence[float], wrong: Sequence[float], threshold: float,
              shipped: float) -> str:
    lines = [f"  {name}: {len(right)} right, {len(wrong)} wrong"]
    for label, values in (("right", right), ("wrong", wrong)):
        if values:
            points = ", ".join(f"p{p:g} {quantile(values, p / 100):.3f}"
                               for p in (0.5, 1, 5, 50))
            lines.append(f"    {label:5s}: min {min(values):.3f}, {points}")
    lines.append(_refused(right, wrong, threshold, "calibrated"))
    lines.append(_refused(right, wrong, shipped, "shipped default"))
    return "\n".join(lines)


def translation_confidences() -> tuple[list[float], list[float]]:
    """Return the confidences of right and wrong LT answers on the validation data."""
    from lang2ltl2_grounding.core.lt.lifted_dataset import load_dataset
    from lang2ltl2_grounding.core.lt.translator import EmbeddedTranslator

    from lang2ltl2_eval.lt.evaluate import evaluate, split_compositions
    from lang2ltl2_eval.lt.phrasings import PHRASING_VALIDATION_FILE, load_new_phrasings
    from lang2ltl2_eval.lt.splits import utterance_split

    translator = EmbeddedTranslator(min_confidence=0.0)
    validation = utterance_split(load_dataset(), 0).validation
    right: list[float] = []
    wrong: list[float] = []
    for name, examples in (("validation", list(validation)),
                           ("validation compositions", split_compositions(validation)),
                           ("phrasing validation", load_new_phrasings(PHRASING_VALIDATION_FILE))):
        result = evaluate(name, translator.translate_batch, examples)
        right.extend(result.right_confidences)
        wrong.extend(result.wrong_confidences)
    return right, wrong


def grounding_similarities(maps: Sequence[str], seeds: int, limit: int | None
                           ) -> dict[str, tuple[list[float], list[float]]]:
    """Return right and wrong similarities of REG's best landmarks and SPG's choices."""
    from lang2ltl2_grounding.core.embeddings import open_embedding_cache
    from lang2ltl2_grounding.core.errors import GroundingError
    from lang2ltl2_grounding.core.factory import build_pipeline
    from lang2ltl2_grounding.core.pipeline import referring_phrases
    from lang2ltl2_grounding.core.reg import LandmarkRanker
    from lang2ltl2_grounding.core.types import SpatialPredicate

    from lang2ltl2_eval.spatial.harness import generated_cases
    from lang2ltl2_eval.spatial.maps import load_or_build_map

    found: dict[str, tuple[list[float], list[float]]] = {"reg": ([], []), "spg": ([], [])}
    for city in maps:
        semantic_map = load_or_build_map(city)
        pipeline: Any = build_pipeline(semantic_map)  # its embedded ranker and grounder
        # REG without its own floor, so the whole distribution shows
        ranker = LandmarkRanker(list(semantic_map.landmarks.values()), pipeline.ranker.embedder,
                                min_similarity=0.0, map_name=semantic_map.name,
                                cache=open_embedding_cache())
        for seed in range(seeds):
            for case in generated_cases(semantic_map, city, seed, limit):
                for truth in case.expressions:
                    predicate = SpatialPredicate(
                        symbol=truth.symbol, expression=truth.text, relation=truth.relation,
                        figure=truth.figure, grounds=tuple(truth.grounds))
                    phrases = referring_phrases([predicate])
                    ranked = ranker.rank_many(phrases, 10)
                    landmarks = [truth.figure_landmark, *truth.ground_landmarks]
                    for candidates, landmark in zip(ranked, landmarks, strict=True):
                        is_right = bool(candidates) and candidates[0].landmark_id == landmark
                        found["reg"][0 if is_right else 1].append(float(candidates[0].score))
                    try:
                        grounding = pipeline.grounder(predicate, ranked[0], ranked[1:],
                                                      case.robot_xy)
                    except GroundingError:
                        continue
                    count = 1 + len(predicate.grounds) if predicate.relation else 1
                    similarity = max(float(grounding.score), 0.0) ** (1.0 / count)
                    is_right = grounding.landmark_id == truth.figure_landmark
                    found["spg"][0 if is_right else 1].append(similarity)
    return found


def verb_coverage() -> tuple[int, list[str]]:
    """Return the number of LT training rows and those without a verb outside their places."""
    from lang2ltl2_grounding.core.acceptance import command_verbs
    from lang2ltl2_grounding.core.lt.lifted_dataset import load_dataset

    from lang2ltl2_eval.lt.phrasings import load_training_phrasings
    from lang2ltl2_eval.lt.splits import utterance_split

    rows = [*utterance_split(load_dataset(), 0).train, *load_training_phrasings()]
    return len(rows), [row.utterance for row in rows if not command_verbs(row.utterance)]


def main(argv: list[str] | None = None) -> int:
    """Print the calibration of every acceptance threshold."""
    from lang2ltl2_grounding.core import acceptance

    parser = argparse.ArgumentParser(
        prog="python -m lang2ltl2_eval.acceptance_calibration", description=__doc__.split("\n")[0])
    parser.add_argument("--quantile", type=float, default=0.001,
                        help="share of right answers one threshold may refuse (default 0.001)")
    parser.add_argument("--maps", default="boston,auckland,blackstone,helsinki",
                        help="held-out maps for the grounding floor (not city1..city4)")
    parser.add_argument("--seeds", type=int, default=2, help="generated seeds per map")
    parser.add_argument("--limit", type=int, default=None, help="cases per map and seed")
    parser.add_argument("--skip", default="", help="comma list of parts to skip: lt,grounding")
    args = parser.parse_args(argv)
    skip = set(filter(None, args.skip.split(",")))
    results: dict[str, Any] = {}
    if "lt" not in skip:
        right, wrong = translation_confidences()
        threshold = floor_of(right, args.quantile)
        results["min_translation_confidence"] = threshold
        print("translation confidence (LT validation data):")
        print(_describe("answers", right, wrong, threshold,
                        acceptance.DEFAULT_MIN_TRANSLATION_CONFIDENCE))
    if "grounding" not in skip:
        maps = [name for name in args.maps.split(",") if name]
        found = grounding_similarities(maps, args.seeds, args.limit)
        right = found["reg"][0] + found["spg"][0]
        threshold = floor_of(right, args.quantile)
        results["min_grounding_similarity"] = threshold
        print(f"grounding similarity (maps {', '.join(maps)}, {args.seeds} seed(s)):")
        for step, (step_right, step_wrong) in found.items():
            print(_describe(f"{step} choices", step_right, step_wrong, threshold,
                            acceptance.DEFAULT_MIN_GROUNDING_SIMILARITY))
    total, verbless = verb_coverage()
    print(f"verb check (LT training rows): {len(verbless)} of {total} have no verb outside "
          f"their places ({100 * len(verbless) / total:.2f}%), e.g.:")
    for utterance in verbless[:8]:
        print(f"    {utterance}")
    print("calibrated: " + ", ".join(f"{name} {value:.2f}" for name, value in results.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
