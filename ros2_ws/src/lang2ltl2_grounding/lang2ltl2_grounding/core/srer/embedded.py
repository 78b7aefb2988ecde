"""The embedded SRER backend: the committed BiGRU span tagger, then lifting and parsing."""

from __future__ import annotations

import threading
from collections.abc import Sequence
from pathlib import Path

from lang2ltl2_grounding.core.srer.lifting import lift, validate_command
from lang2ltl2_grounding.core.srer.tagger import DEFAULT_MODEL_PATH, SpanTagger
from lang2ltl2_grounding.core.srer.text import tokenize
from lang2ltl2_grounding.core.types import LiftedCommand

__all__ = ["EmbeddedSpatialReferenceRecognizer"]


class EmbeddedSpatialReferenceRecognizer:
    """Find, parse and lift the referring expressions of a command, offline, on the CPU.

    The span tagger (about 1 M parameters, ``models/srer/tagger.pt``, checked against its
    SHA-256) marks each referring expression; :func:`~lang2ltl2_grounding.core.srer.lifting.
    lift` assigns symbols and parses each expression into figure / relation / grounds.

    Args:
        model_path: the tagger file; default: the committed model.
        tagger: an already loaded tagger (overrides ``model_path``).
        threads: torch CPU threads for inference (1: the embedded backend shares the CPU).

    """

    def __init__(
        self,
        model_path: Path | str = DEFAULT_MODEL_PATH,
        tagger: SpanTagger | None = None,
        threads: int = 1,
    ) -> None:
        if tagger is None:
            import torch

            if threads > 0 and torch.get_num_threads() > threads:
                torch.set_num_threads(threads)
            tagger = SpanTagger.load(Path(model_path))
        self.tagger = tagger
        self._lock = threading.Lock()

    def find_expressions(self, command: str) -> list[tuple[int, int]]:
        """Return the character spans (start, end) of the REs of an already validated command."""
        return self.find_expressions_many([command])[0]

    def find_expressions_many(
        self, commands: Sequence[str], batch_size: int = 128
    ) -> list[list[tuple[int, int]]]:
        """Return :meth:`find_expressions` of each command, tagging them in batches."""
        tokenized = [tokenize(command) for command in commands]
        results: list[list[tuple[int, int]]] = []
        for offset in range(0, len(tokenized), batch_size):
            batch = tokenized[offset: offset + batch_size]
            with self._lock:
                spans = self.tagger.predict_spans([[t.text for t in tokens] for tokens in batch])
            for tokens, found in zip(batch, spans, strict=True):
                results.append([(tokens[s].start, tokens[e - 1].end) for s, e in found]
                               if tokens else [])
        return results

    def recognize(self, command: str) -> LiftedCommand:
        """Return the lifted command and one spatial predicate per symbol.

        Raises InvalidCommandError (empty, over 2,000 characters, not text) and
        UnsupportedCommandError (no referring expression, more than five).
        """
        text = validate_command(command)
        return lift(text, self.find_expressions(text))
