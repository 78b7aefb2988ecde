"""The SRER dev set: hand-written commands and relation phrases, scored on the whole recognizer.

``data/dev_commands.jsonl`` (one command a line: ``command`` and its ``expressions`` with
``text``, canonical ``relation``, ``figure`` and ``grounds``) and ``data/dev_relations.jsonl``
(relation phrases no lexicon lists, each with the relation it should map to, or ``"refuse"``)
were written by hand for developing the SRER, apart from the training generator and from the
evaluation's data, and are never trained on. A command is right when the recognizer's
predicates and lifted command equal the truth by the evaluation's exact-match rule
(:func:`lang2ltl2_eval.spatial.metrics.srer_matches`).

    python -m lang2ltl2_eval.srer.dev          # prints both accuracies, every miss, latency
"""

from __future__ import annotations

import argparse
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lang2ltl2_grounding.core.errors import UnsupportedCommandError
from lang2ltl2_grounding.core.types import LIFTED_SYMBOLS

from lang2ltl2_eval.spatial.metrics import srer_matches

__all__ = ["DEV_COMMANDS_FILE", "DEV_RELATIONS_FILE", "DevCase", "latency_line",
           "load_dev_commands", "main", "score_commands", "score_relations"]

_DATA = Path(__file__).resolve().parent / "data"
DEV_COMMANDS_FILE = _DATA / "dev_commands.jsonl"
DEV_RELATIONS_FILE = _DATA / "dev_relations.jsonl"


@dataclass(frozen=True)
class DevTruth:
    """One expression's truth (the fields ``srer_matches`` compares)."""

    symbol: str
    text: str
    relation: str
    figure: str
    grounds: tuple[str, ...]


@dataclass(frozen=True)
class DevCase:
    """A dev command, its lifted command and expressions."""

    id: str
    command: str
    lifted_command: str
    expressions: tuple[DevTruth, ...]


def load_dev_commands(path: Path = DEV_COMMANDS_FILE) -> list[DevCase]:
    """Return the dev commands, lifted by replacing each distinct expression with a symbol."""
    cases = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.strip():
            continue
        data = json.loads(line)
        truths: list[DevTruth] = []
        symbol_of: dict[str, str] = {}
        for item in data["expressions"]:
            key = item["text"].lower()
            if key not in symbol_of:
                symbol_of[key] = LIFTED_SYMBOLS[len(symbol_of)]
                truths.append(DevTruth(symbol_of[key], item["text"], item["relation"],
                                       item["figure"], tuple(item["grounds"])))
        lifted = data["command"]
        for text in sorted(symbol_of, key=len, reverse=True):
            lifted = re.sub(re.escape(text), symbol_of[text], lifted, flags=re.IGNORECASE)
        cases.append(DevCase(data["id"], data["command"], lifted, tuple(truths)))
    return cases


def score_commands(recognizer: Any, cases: Sequence[DevCase]) -> tuple[float, list[str]]:
    """Return the exact-match accuracy of ``recognizer`` on the cases and a line per miss."""
    right, misses = 0, []
    for case in cases:
        try:
            lifted = recognizer.recognize(case.command)
        except UnsupportedCommandError as error:
            misses.append(f"{case.id}: {case.command!r}: refused: {error}")
            continue
        if srer_matches(lifted.predicates, lifted.lifted_command, case.expressions,
                        case.lifted_command):
            right += 1
            continue
        found = [(p.relation, p.figure, p.grounds) for p in lifted.predicates]
        misses.append(f"{case.id}: {case.command!r}: got {lifted.lifted_command!r} {found}")
    return right / max(1, len(cases)), misses


def score_relations(matcher: Any, path: Path = DEV_RELATIONS_FILE
                    ) -> tuple[float, list[str]]:
    """Return the accuracy of a RelationMatcher on the unlisted phrases and a line per miss."""
    rows = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line]
    right, misses = 0, []
    for row in rows:
        try:
            answer = matcher.match(row["phrase"], row["grounds"])
        except UnsupportedCommandError:
            answer = "refuse"
        if answer == row["relation"]:
            right += 1
        else:
            misses.append(f"{row['phrase']!r}: {answer}, expected {row['relation']}")
    return right / max(1, len(rows)), misses


def latency_line(recognizer: Any, commands: Sequence[str], rounds: int = 3) -> str:
    """Return the p50 / p90 of one ``recognize`` call over the commands (after a warm-up)."""
    import statistics
    import time

    timings = []
    for command in [*commands[:5], *(list(commands) * rounds)]:
        started = time.perf_counter()
        try:
            recognizer.recognize(command)
        except UnsupportedCommandError:
            pass
        timings.append((time.perf_counter() - started) * 1000.0)
    timings = sorted(timings[5:])
    p90 = timings[int(0.9 * (len(timings) - 1))]
    return (f"latency per command ({len(timings)} calls, one thread): p50 "
            f"{statistics.median(timings):.2f} ms, p90 {p90:.2f} ms")


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: print the dev accuracies and misses."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", type=Path, default=None, help="a tagger file to score")
    arguments = parser.parse_args(argv)
    from lang2ltl2_grounding.core.srer import EmbeddedSpatialReferenceRecognizer

    options = {"model_path": arguments.model} if arguments.model else {}
    recognizer = EmbeddedSpatialReferenceRecognizer(**options)
    cases = load_dev_commands()
    accuracy, misses = score_commands(recognizer, cases)
    print(f"dev commands: {len(cases)}, exact match {accuracy:.3f}")
    for miss in misses:
        print("  " + miss)
    print(latency_line(recognizer, [case.command for case in cases]))
    relation_accuracy, relation_misses = score_relations(recognizer.relations)
    print(f"dev relation phrases: accuracy {relation_accuracy:.3f}")
    for miss in relation_misses:
        print("  " + miss)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
