"""The shipped SRER tagger on its held-out commands (``srer/data/held_out.jsonl``).

Held-out lifted utterances filled with held-out cities' names and object nouns
(``lang2ltl2_eval.srer.synthetic``), scored through the whole recognizer; the tagger's own
figures are in ``lang2ltl2_grounding/models/srer/metrics.json``.
"""

from __future__ import annotations

import pytest
from lang2ltl2_eval.srer.synthetic import HELD_OUT_FILE, Example
from lang2ltl2_grounding.core.srer import EmbeddedSpatialReferenceRecognizer

#: Floor on whole-command exact span match over the committed held-out commands (held-out
#: utterances x held-out cities' names and object nouns, with the generator's conversational
#: framing and made-up relation phrases since 2026-12-23: the tagger before them scored 0.740
#: on these, 0.905 on the set before); metrics.json has the measured value (0.901).
HELD_OUT_EXACT_MATCH_FLOOR = 0.88
HELD_OUT_SPAN_F1_FLOOR = 0.94


@pytest.fixture(scope="module")
def recognizer() -> EmbeddedSpatialReferenceRecognizer:
    return EmbeddedSpatialReferenceRecognizer()


def test_held_out_accuracy(recognizer: EmbeddedSpatialReferenceRecognizer) -> None:
    """Span accuracy of the whole recognizer on commands it never saw (see synthetic.py)."""
    path = HELD_OUT_FILE
    examples = [Example.from_json(line) for line in path.read_text().splitlines()]
    assert len(examples) >= 1000
    exact = true_positive = predicted = gold = 0
    commands = [" ".join(example.tokens) for example in examples]
    all_spans = recognizer.find_expressions_many(commands)
    for example, command, spans in zip(examples, commands, all_spans, strict=True):
        expected = [" ".join(example.tokens[s:e]) for s, e in example.spans]
        found = [command[s:e] for s, e in spans]
        exact += found == expected
        true_positive += len(set(found) & set(expected))
        predicted += len(set(found))
        gold += len(set(expected))
    exact_match = exact / len(examples)
    precision, recall = true_positive / max(1, predicted), true_positive / max(1, gold)
    f1 = 2 * precision * recall / (precision + recall)
    print(f"held-out: {len(examples)} commands, exact match {exact_match:.3f}, span F1 {f1:.3f}")
    assert exact_match >= HELD_OUT_EXACT_MATCH_FLOOR
    assert f1 >= HELD_OUT_SPAN_F1_FLOOR
