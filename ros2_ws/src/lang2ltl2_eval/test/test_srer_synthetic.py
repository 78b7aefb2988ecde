"""The SRER command generator: its held-out split keeps utterances and names out of training."""

from __future__ import annotations

import pytest
from lang2ltl2_eval.srer.synthetic import (
    HELD_OUT_CITIES,
    SyntheticGenerator,
    load_cities,
    load_lifted_utterances,
    split_utterances,
)
from semantic_map.core.paths import lang2ltl_data_folder


@pytest.fixture(scope="module")
def generators() -> tuple[SyntheticGenerator, SyntheticGenerator]:
    folder = lang2ltl_data_folder()
    return (SyntheticGenerator.from_data(folder, "train", 0),
            SyntheticGenerator.from_data(folder, "held_out", 1))


def test_the_held_out_split_shares_no_utterance_or_name_with_training(
        generators: tuple[SyntheticGenerator, SyntheticGenerator]) -> None:
    train, held_out = generators
    assert train.utterances and held_out.utterances
    assert not set(train.utterances) & set(held_out.utterances)
    assert not set(train.names) & set(held_out.names) - _shared_names()
    first, second = split_utterances(load_lifted_utterances(lang2ltl_data_folder()))
    assert (first, second) == (train.utterances, held_out.utterances)  # fixed


def _shared_names() -> set[str]:
    """Names that a held-out city and a training city both have (chains: "Starbucks")."""
    cities = load_cities(lang2ltl_data_folder())
    held = {name for city in HELD_OUT_CITIES for name in cities.get(city, {})}
    trained = {name for city, names in cities.items() if city not in HELD_OUT_CITIES
               for name in names}
    return held & trained


def test_examples_mark_spans_over_their_tokens_and_are_seeded(
        generators: tuple[SyntheticGenerator, SyntheticGenerator]) -> None:
    train, _ = generators
    folder = lang2ltl_data_folder()
    again = SyntheticGenerator.from_data(folder, "train", 0)
    examples = train.examples(200)
    assert examples == again.examples(200)
    for example in examples:
        assert example.spans and len(example.spans) == len(example.symbols)
        for start, end in example.spans:
            assert 0 <= start < end <= len(example.tokens)
        assert type(example).from_json(example.to_json()) == example


def test_examples_carry_well_formed_role_tags(
        generators: tuple[SyntheticGenerator, SyntheticGenerator]) -> None:
    from lang2ltl2_grounding.core.srer.roles import ALLOWED, ROLE_TAGS, expressions_from_tags

    train, _ = generators
    roles_seen: set[str] = set()
    for example in train.examples(400):
        assert len(example.tags) == len(example.tokens)
        index = [ROLE_TAGS.index(tag) for tag in example.tags]
        assert all(ALLOWED[a, b] for a, b in zip(index, index[1:], strict=False))
        assert [e.span for e in expressions_from_tags(example.tags)] == list(example.spans)
        roles_seen.update(example.tags)
    assert roles_seen == set(ROLE_TAGS)  # figure-less REs (B-R) and fillers (I-X) are drawn
