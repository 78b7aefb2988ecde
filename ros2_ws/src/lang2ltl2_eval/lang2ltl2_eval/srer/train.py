"""Train the SRER role tagger on synthetic commands and report held-out accuracy.

    python -m lang2ltl2_eval.srer.train \
        [--data-dir data/lang2ltl] [--out lang2ltl2_grounding/models/srer] \
        [--held-out lang2ltl2_eval/srer/data/held_out.jsonl]

Writes ``tagger.pt`` + ``tagger.pt.sha256`` (the model) and ``metrics.json`` (tag and span
accuracy on the held-out commands, the whole recognizer's exact match on the hand-written dev
set, ``lang2ltl2_eval.srer.dev``) into ``--out`` (default: the runtime package's shipped model
folder), and the held-out commands themselves (held-out lifted utterances filled with
held-out cities' names and object nouns) to ``--held-out`` (default: this package's
``data/held_out.jsonl``). One CPU thread; about 13 minutes.
"""

from __future__ import annotations

import argparse
import collections
import json
import random
import time
from collections.abc import Sequence
from pathlib import Path

from lang2ltl2_grounding.core.srer.roles import expressions_from_tags
from lang2ltl2_grounding.core.srer.tagger import DEFAULT_MODEL_PATH, TAGS, SpanTagger

from lang2ltl2_eval.srer.synthetic import HELD_OUT_FILE, Example, SyntheticGenerator

__all__ = ["evaluate", "main", "train"]


def _default_data_dir() -> Path:
    """Return the repository's copy of the Lang2LTL data (data/lang2ltl)."""
    from semantic_map.core.paths import lang2ltl_data_folder

    return lang2ltl_data_folder()


def _tags(example: Example) -> list[int]:
    """Return the role tag ids (``TAGS``) of an example."""
    return [TAGS.index(tag) for tag in example.tags]


def evaluate(tagger: SpanTagger, examples: Sequence[Example], batch_size: int = 256
             ) -> dict[str, float]:
    """Return accuracy on examples: command exact match (spans, and every tag), span P/R/F1."""
    exact = exact_tags = true_positives = predicted_count = gold_count = 0
    for offset in range(0, len(examples), batch_size):
        batch = examples[offset: offset + batch_size]
        tag_lists = tagger.predict_tags([list(e.tokens) for e in batch])
        for example, tags in zip(batch, tag_lists, strict=True):
            predicted = [e.span for e in expressions_from_tags(tags)]
            gold = set(map(tuple, example.spans))
            found = set(predicted)
            exact += gold == found
            exact_tags += tuple(tags) == tuple(example.tags)
            true_positives += len(gold & found)
            predicted_count += len(found)
            gold_count += len(gold)
    precision = true_positives / max(1, predicted_count)
    recall = true_positives / max(1, gold_count)
    return {
        "commands": len(examples),
        "command_exact_match": exact / max(1, len(examples)),
        "command_exact_tags": exact_tags / max(1, len(examples)),
        "span_precision": precision,
        "span_recall": recall,
        "span_f1": 2 * precision * recall / max(1e-9, precision + recall),
    }


def train(
    train_examples: Sequence[Example],
    epochs: int = 5,
    batch_size: int = 64,
    learning_rate: float = 2e-3,
    word_dropout: float = 0.15,
    seed: int = 0,
    log: bool = True,
) -> SpanTagger:
    """Return a tagger trained on ``train_examples``."""
    import torch

    torch.manual_seed(seed)
    counts = collections.Counter(t.lower() for e in train_examples for t in e.tokens)
    vocabulary = ["<pad>", "<unk>"] + sorted(w for w, n in counts.items() if n >= 2)
    tagger = SpanTagger.create(vocabulary)
    network = tagger.network
    optimizer = torch.optim.Adam(network.parameters(), lr=learning_rate)
    loss_function = torch.nn.CrossEntropyLoss(ignore_index=-1)
    order = list(range(len(train_examples)))
    generator = random.Random(seed)
    steps = epochs * ((len(order) + batch_size - 1) // batch_size)
    scheduler = torch.optim.lr_scheduler.OneCycleLR(optimizer, learning_rate, total_steps=steps)
    for epoch in range(epochs):
        network.train()
        generator.shuffle(order)
        # Batches of similar length waste less time on padding; their order stays random.
        chunk = batch_size * 32
        order = [i for c in range(0, len(order), chunk)
                 for i in sorted(order[c: c + chunk], key=lambda i: len(train_examples[i].tokens))]
        batches = [order[o: o + batch_size] for o in range(0, len(order), batch_size)]
        generator.shuffle(batches)
        started, total = time.perf_counter(), 0.0
        for batch_indices in batches:
            batch = [train_examples[i] for i in batch_indices]
            words, shapes, ngrams, lengths = tagger.encode([list(e.tokens) for e in batch])
            if word_dropout:
                mask = (torch.rand(words.shape) < word_dropout) & (words > 1)
                words = words.masked_fill(mask, 1)
            targets = torch.full(words.shape, -1, dtype=torch.int64)
            for row, example in enumerate(batch):
                targets[row, : len(example.tokens)] = torch.tensor(_tags(example))
            scores = network(words, shapes, ngrams, lengths)
            loss = loss_function(scores.reshape(-1, scores.shape[-1]), targets.reshape(-1))
            optimizer.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(network.parameters(), 5.0)
            optimizer.step()
            scheduler.step()
            total += float(loss.detach()) * len(batch)
        if log:
            print(f"epoch {epoch + 1}/{epochs}: loss {total / len(order):.4f} "
                  f"({time.perf_counter() - started:.0f} s)", flush=True)
    network.eval()
    return tagger


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: generate data, train, evaluate on the held-out part, save."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data-dir", type=Path, default=_default_data_dir())
    parser.add_argument("--out", type=Path, default=DEFAULT_MODEL_PATH.parent)
    parser.add_argument("--held-out", type=Path, default=HELD_OUT_FILE,
                        help="where the held-out commands go (JSON lines)")
    parser.add_argument("--train-commands", type=int, default=48000)
    parser.add_argument("--held-out-commands", type=int, default=1500)
    parser.add_argument("--epochs", type=int, default=5)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    arguments = parser.parse_args(argv)

    import torch

    torch.set_num_threads(arguments.threads)
    started = time.perf_counter()
    train_generator = SyntheticGenerator.from_data(arguments.data_dir, "train", arguments.seed)
    held_generator = SyntheticGenerator.from_data(arguments.data_dir, "held_out",
                                                  arguments.seed + 1)
    train_examples = train_generator.examples(arguments.train_commands)
    held_examples = held_generator.examples(arguments.held_out_commands)
    print(f"{len(train_generator.utterances)} train / {len(held_generator.utterances)} held-out "
          f"utterances, {len(train_generator.names)} train / {len(held_generator.names)} "
          f"held-out names", flush=True)
    tagger = train(train_examples, epochs=arguments.epochs, seed=arguments.seed)
    metrics: dict[str, object] = dict(evaluate(tagger, held_examples))
    from lang2ltl2_grounding.core.srer import EmbeddedSpatialReferenceRecognizer

    from lang2ltl2_eval.srer.dev import load_dev_commands, score_commands

    dev_cases = load_dev_commands()
    metrics["dev_commands"] = len(dev_cases)
    metrics["dev_exact_match"] = score_commands(
        EmbeddedSpatialReferenceRecognizer(tagger=tagger), dev_cases)[0]
    metrics["train_commands"] = len(train_examples)
    metrics["epochs"] = arguments.epochs
    metrics["train_seconds"] = round(time.perf_counter() - started, 1)
    out = arguments.out
    out.mkdir(parents=True, exist_ok=True)
    checksum = tagger.save(out / "tagger.pt")
    arguments.held_out.parent.mkdir(parents=True, exist_ok=True)
    with arguments.held_out.open("w", encoding="utf-8") as handle:
        for example in held_examples:
            handle.write(example.to_json() + "\n")
    metrics["sha256"] = checksum
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n", encoding="utf-8")
    print(json.dumps(metrics, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
