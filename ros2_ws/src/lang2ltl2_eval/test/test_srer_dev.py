"""The shipped SRER on its hand-written dev set (``srer/data/dev_*.jsonl``, never trained on).

Scored through the whole embedded recognizer by the evaluation's exact-match rule
(``lang2ltl2_eval.srer.dev``); ``python -m lang2ltl2_eval.srer.dev`` prints every miss.
"""

from __future__ import annotations

import json
import re

import pytest
from lang2ltl2_eval.srer.dev import (
    load_dev_commands,
    score_commands,
    score_relations,
)
from lang2ltl2_grounding.core.srer import EmbeddedSpatialReferenceRecognizer
from lang2ltl2_grounding.core.srer.tagger import DEFAULT_MODEL_PATH

#: Floors on the dev set (the measured values are in models/srer/metrics.json).
DEV_EXACT_MATCH_FLOOR = 0.90
DEV_RELATION_FLOOR = 0.70


@pytest.fixture(scope="module")
def recognizer() -> EmbeddedSpatialReferenceRecognizer:
    return EmbeddedSpatialReferenceRecognizer()


def test_dev_set_is_well_formed() -> None:
    cases = load_dev_commands()
    assert len(cases) >= 100
    for case in cases:
        assert 1 <= len(case.expressions) <= 5
        for truth in case.expressions:
            assert truth.text.lower() in case.command.lower()
            assert re.search(rf"\b{truth.symbol}\b", case.lifted_command)


def test_dev_exact_match(recognizer: EmbeddedSpatialReferenceRecognizer) -> None:
    accuracy, misses = score_commands(recognizer, load_dev_commands())
    print(f"dev exact match {accuracy:.3f}; misses:", *misses, sep="\n  ")
    metrics = json.loads(DEFAULT_MODEL_PATH.with_name("metrics.json").read_text())
    assert metrics["dev_exact_match"] == pytest.approx(accuracy)
    assert accuracy >= DEV_EXACT_MATCH_FLOOR


def test_dev_unlisted_relations(recognizer: EmbeddedSpatialReferenceRecognizer) -> None:
    accuracy, misses = score_relations(recognizer.relations)
    print(f"dev relation phrases {accuracy:.3f}; misses:", *misses, sep="\n  ")
    assert accuracy >= DEV_RELATION_FLOOR
